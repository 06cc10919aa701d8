# Redocly's configuration for api/openapi.json (tests/contract/lint.mjs):
# the recommended ruleset as it is; lint.mjs fails on any error or warning.
extends:
  - recommended
