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

# drive.battery through the CLI, every model: at t = 0 all four motors are
# at stall at full duty, so each is its resistance R = V_nom / I_stall in
# series with the battery's and the wiring's R_b, four such branches in
# parallel: V_bus = V_nom / (1 + 4 R_b / R) (issue 27's closed form, here
# 12 / (1 + 4 * 0.025 * 133 / 12) = 5.6917 V), computed by awk, not the model.
battery='{"models": ["exact", "approximate", "approximate_nonholonomic"], "t_end": 0.5, "samples": 11, "robot": {"m0": 50, "m1": 1, "R": 0.0762, "rho": 0.26, "l": 0.27,
 "J0": 4.71, "J1": 0.0029, "J2": 0.00166}, "drive": {"motor": {"nominal_voltage": 12, "stall_torque": 2.425,
 "stall_current": 133, "free_current": 2.7, "free_speed": 556.06, "gear_ratio": 10.71}, "battery":
 {"nominal_voltage": 12, "resistance": 0.02, "wiring_resistance": 0.005},
 "voltage": {"type": "constant", "values": [12, 12, 12, 12]}}}'
bat=$(printf '%s' "$battery" | "$cli" compare --csv) && ok || bad "battery compare failed"
stalls=$(printf '%s\n' "$bat" | awk -F, '
  NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
  $col["t"] == 0 { want = 12 / (1 + 4 * 0.025 * 133 / 12); d = $col["V_bus"] - want
                   if (d < 0) d = -d; if (d <= 1e-9 * 12) n++ }
  END { print n + 0 }')
[ "$stalls" = 3 ] && ok || bad "V_bus at stall is not V_nom / (1 + 4 R_b / R) in all three models ($stalls of 3)"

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
