# Spectral's ruleset for api/openapi.json (tests/contract/lint.mjs): the
# whole spectral:oas set, every rule at its own severity, and lint.mjs fails
# on any problem, warnings included.  The only rule turned off:
extends: ["spectral:oas"]
rules:
  # info.contact names who answers for an API.  This document is served by
  # every copy of the server, in schools and labs that run their own; there
  # is no one contact to give them, and a made-up one would be false.
  info-contact: off
