#!/usr/bin/env bash
# The command-line program: exit statuses, error JSON naming the field for
# every validation rule (tests/validation_cases.tsv), solver failure (exit 1),
# CSV output, and invalid bytes.
set -u
cli=$1
cases=$2
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*" >&2; }

while IFS=$'\t' read -r kind code field body; do
  case "$kind" in ''|'#'*) continue ;; esac
  err=$(printf '%s' "$body" | "$cli" "$kind" 2>&1 >/dev/null)
  rc=$?
  [ "$rc" = 2 ] || { bad "exit $rc (want 2) for: $body"; continue; }
  case "$err" in *"\"code\":\"$code\""*) ;; *) bad "code for: $body -> $err"; continue ;; esac
  if [ "$field" = "-" ]; then
    case "$err" in *'"field"'*) bad "unexpected field for: $body -> $err"; continue ;; esac
  else
    case "$err" in *"\"field\":\"$field\""*) ;; *) bad "field for: $body -> $err"; continue ;; esac
  fi
  ok
done < "$cases"

valid='{"t_end": 1, "samples": 5, "torques": {"type": "constant", "values": [0.05,0.25,-0.05,0.2]}}'
out=$(printf '%s' "$valid" | "$cli" simulate) && ok || bad "valid request failed"
case "$out" in '{"model":"exact"'*'"series":{"t":[0,0.25,0.5,0.75,1]'*) ok ;; *) bad "unexpected output: ${out:0:120}" ;; esac

csv=$(printf '%s' "$valid" | "$cli" simulate --csv)
[ "$(printf '%s\n' "$csv" | wc -l)" = 6 ] && ok || bad "csv rows"
case "$csv" in 't,x,y,psi,v_xi,v_eta,omega,w1,w2,w3,w4,M1,M2,M3,M4,kinetic_energy,work,constraint_residual,F1,F2,F3,F4'*) ok ;; *) bad "csv header: ${csv:0:80}" ;; esac

cmp=$(printf '%s' "$valid" | "$cli" compare --csv)
[ "$(printf '%s\n' "$cmp" | grep -c '^approximate,')" = 5 ] && ok || bad "compare csv rows"

# characterize: the constants per model and direction (values: test_characterize.c)
chr=$("$cli" characterize "$(dirname "$cases")/../examples/characterize.json") && ok || bad "characterize failed"
case "$chr" in '{"models":{"exact":{"forward":{"kS":'*'"rotation":{"kS":'*'"approximate":{'*) ok ;; *) bad "characterize output: ${chr:0:120}" ;; esac

# solver failure on valid input: exit 1 with the solver's reason
err=$(printf '%s' '{"t_end": 10, "solver": {"max_steps": 10}, "torques": {"type": "constant", "values": [0.05,0.25,-0.05,0.2]}}' | "$cli" simulate 2>&1 >/dev/null)
rc=$?
[ "$rc" = 1 ] && ok || bad "solver failure exit $rc"
case "$err" in *'"code":"step_limit"'*'step cap of 10 steps'*) ok ;; *) bad "step_limit message: $err" ;; esac

# invalid UTF-8 and a NUL byte
printf '{"t_end": 1, "model": "\xff"}' | "$cli" simulate 2>/dev/null; [ $? = 2 ] && ok || bad "invalid utf-8"
printf '{"t_end": 1, "model": "ex\x00act"}' | "$cli" simulate 2>/dev/null; [ $? = 2 ] && ok || bad "NUL byte"
"$cli" simulate /nonexistent/file 2>/dev/null; [ $? = 2 ] && ok || bad "missing file"
"$cli" frobnicate 2>/dev/null; [ $? = 2 ] && ok || bad "unknown command"

echo "test_cli: $pass passed, $fail failed"
[ "$fail" = 0 ]
