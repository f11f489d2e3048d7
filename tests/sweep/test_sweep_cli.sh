#!/bin/sh
# test_sweep_cli.sh BHLSIM SOURCE_DIR: bad sweep files are refused with one line
# FILE: key.path: reason and exit 2, before anything starts (no output directory); a sweep's
# --out follows the rules of every output and is continued only when it holds the same sweep.
set -u
B=$1
S=$2
W=${TMPDIR:-/tmp}/bhl-sweep-cli-$$
mkdir -p "$W"
cd "$W" || exit 1
fails=0
fail() { echo "FAIL: $*" >&2; fails=$((fails + 1)); }
SC=$S/tests/sweep/data/short_lift.json
MA=$S/tests/sweep/data/../../../assets/machines/hmk102b.json

# bad NAME 'JSON' 'MESSAGE': the sweep file NAME.json is refused with exactly MESSAGE, exit 2,
# and no output directory appears
bad() {
    printf '%s\n' "$2" >"$1.json"
    "$B" sweep "$1.json" --out "$W/o-$1" >"$W/out" 2>"$W/err"
    rc=$?
    [ "$rc" = 2 ] || fail "$1: exit $rc (want 2): $(cat "$W/err")"
    [ "$(wc -l <"$W/err")" = 1 ] || fail "$1: stderr has $(wc -l <"$W/err") lines: $(cat "$W/err")"
    [ "$(cat "$W/err")" = "$3" ] || fail "$1: stderr: $(cat "$W/err") (want: $3)"
    [ -e "$W/o-$1" ] && fail "$1: a refused sweep created its output directory"
    ls -d "$W"/o-"$1".tmp-* >/dev/null 2>&1 && fail "$1: a temporary was left"
}
H='"name": "x", "scenario": "'$SC'"'
bad unknown "{$H, \"axes\": [{\"key\": \"hydraulics.valve.main_relief.crak_bar\", \"values\": [1]}]}" \
    "unknown.json: axes[0].key: the machine ($MA) has no hydraulics.valve.main_relief.crak_bar"
bad neither "{$H, \"axes\": [{\"key\": \"payload\", \"values\": [1]}]}" \
    "neither.json: axes[0].key: \"payload\" is a key of neither the scenario ($SC) nor the machine ($MA)"
bad deep "{$H, \"axes\": [{\"key\": \"initial.lift_mm\", \"values\": [1]}]}" \
    "deep.json: axes[0].key: the scenario ($SC) has no initial.lift_mm"
bad empty "{$H, \"axes\": [{\"key\": \"payload_kg\", \"values\": []}]}" \
    "empty.json: axes[0].values: empty (an axis needs at least one value)"
bad empty_range "{$H, \"axes\": [{\"key\": \"payload_kg\", \"range\": {\"start\": 10, \"stop\": 0, \"step\": 1}}]}" \
    "empty_range.json: axes[0].range: gives no values (from 10 to 0 in steps of 1)"
bad zero_step "{$H, \"axes\": [{\"key\": \"payload_kg\", \"range\": {\"start\": 0, \"stop\": 10, \"step\": 0}}]}" \
    "zero_step.json: axes[0].range.step: must not be 0"
bad string_value "{$H, \"axes\": [{\"key\": \"payload_kg\", \"values\": [100, \"heavy\"]}]}" \
    "string_value.json: axes[0].values[1]: must be a number, like payload_kg (is a string)"
bad object_key "{$H, \"axes\": [{\"key\": \"hydraulics.valve.main_relief\", \"values\": [1]}]}" \
    "object_key.json: axes[0].key: hydraulics.valve.main_relief is an object; an axis sets a number, a string or a boolean"
bad set_curve "{$H, \"axes\": [{\"key\": \"inputs.lift_spool_mm\", \"values\": [1]}]}" \
    "set_curve.json: axes[0].key: inputs.lift_spool_mm is an input curve: an axis can scale it (\"op\": \"scale\"), not set it"
bad scale_string "{$H, \"axes\": [{\"key\": \"hydraulics.engine.governor\", \"op\": \"scale\", \"values\": [2]}]}" \
    "scale_string.json: axes[0].op: \"scale\" needs a number, a list of numbers or an input curve (hydraulics.engine.governor is a string)"
bad million "{$H, \"axes\": [{\"key\": \"payload_kg\", \"range\": {\"start\": 0, \"stop\": 999, \"count\": 1000}}, {\"key\": \"hydraulics.valve.main_relief.crack_bar\", \"range\": {\"start\": 200, \"stop\": 225, \"count\": 1000}}]}" \
    "million.json: 1000000 cases (more than 100000): pass --yes to run them"
bad payload_range "{$H, \"axes\": [{\"key\": \"payload_kg\", \"values\": [0, 30000]}]}" \
    "payload_range.json: axes[0].values: payload_kg = 30000: payload_kg: must be in [0, 20000] (is 30000)"
bad relief_negative "{$H, \"axes\": [{\"key\": \"hydraulics.valve.main_relief.crack_bar\", \"values\": [215, -5]}]}" \
    "relief_negative.json: axes[0].values: crack_bar = -5: hydraulics.valve.main_relief.crack_bar: must be in [0, 2000] (is -5)"
bad no_axes "{$H}" "no_axes.json: axes: missing (required array)"
bad unknown_top "{$H, \"axis\": []}" "unknown_top.json: axis: unknown key"
bad two_kinds "{$H, \"axes\": [{\"key\": \"payload_kg\", \"values\": [1], \"range\": {\"start\": 0, \"stop\": 1, \"step\": 1}}]}" \
    "two_kinds.json: axes[0]: needs exactly one of \"values\", \"range\" and \"random\""
bad same_name "{$H, \"axes\": [{\"key\": \"payload_kg\", \"values\": [1]}, {\"key\": \"payload_kg\", \"values\": [2]}]}" \
    "same_name.json: axes[1].name: \"payload_kg\" is the name of axes[0] too: give one of them a \"name\""
bad no_scenario '{"name": "x", "scenario": "nosuch.json", "axes": [{"key": "payload_kg", "values": [1]}]}' \
    "no_scenario.json: scenario: nosuch.json: cannot open: No such file or directory"
bad truncated '{"name": "x",' \
    "truncated.json: line 1, column 14: invalid JSON (the file ends inside an object, array or string: truncated?)"
bad lhs_samples "{$H, \"combine\": \"latin_hypercube\", \"axes\": [{\"key\": \"payload_kg\", \"random\": {\"min\": 0, \"max\": 1}}]}" \
    "lhs_samples.json: samples: missing (\"latin_hypercube\" needs the number of cases)"
bad plot_axis "{$H, \"axes\": [{\"key\": \"payload_kg\", \"values\": [1]}], \"plots\": [{\"result\": \"end_of_stroke_s\", \"x\": \"crack\"}]}" \
    "plot_axis.json: plots[0]: x: \"crack\" is not an axis of the sweep"
bad traversal '{"name": "../x", "scenario": "'$SC'", "axes": [{"key": "payload_kg", "values": [1]}]}' \
    "traversal.json: name: must be a file name: letters, digits, '.', '_', '-', not starting with '.'"
bad swept_machine "{$H, \"axes\": [{\"key\": \"machine\", \"values\": [\"a.json\"]}]}" \
    "swept_machine.json: axes[0].key: \"machine\" cannot be swept (each case's machine is set by the sweep)"

# arguments
"$B" sweep --help >"$W/out" 2>&1 || fail "sweep --help"
grep -q "usage: bhlsim sweep" "$W/out" || fail "sweep --help shows no usage"
"$B" sweep >/dev/null 2>&1; [ $? = 2 ] || fail "sweep without a file: not exit 2"
"$B" sweep x.json --jobs 0 2>"$W/err"; [ $? = 2 ] || fail "--jobs 0 accepted"
[ "$(cat "$W/err")" = 'bhlsim sweep: --jobs: must be a whole number in [1, 256] (is "0")' ] || fail "--jobs 0: $(cat "$W/err")"
"$B" sweep x.json --partition p 2>"$W/err"; [ $? = 2 ] || fail "--partition without --slurm accepted"
"$B" sweep --status "$W" 2>"$W/err"; [ $? = 2 ] || fail "--status of a directory that is no sweep"

# the output directory: a user's directory is refused, like every output
G="{$H, \"axes\": [{\"key\": \"payload_kg\", \"values\": [0, 1000]}]}"
printf '%s\n' "$G" >good.json
mkdir -p "$W/mine" && echo notes >"$W/mine/notes.txt"
"$B" sweep good.json --out "$W/mine" --quiet 2>"$W/err"; rc=$?
[ $rc = 2 ] || fail "a user's directory as --out: exit $rc"
[ "$(cat "$W/err")" = "bhlsim sweep: --out $W/mine: holds files bhlsim did not write (notes.txt); nothing was written" ] ||
    fail "user's dir: $(cat "$W/err")"
[ "$(ls "$W/mine")" = notes.txt ] || fail "the user's directory changed"
# a sweep, then another sweep into the same directory: refused, the first kept
"$B" sweep good.json --out "$W/sw" --quiet || fail "a good sweep failed"
[ -f "$W/sw/sweep.db" ] && [ -f "$W/sw/cases/000001/out/summary.json" ] || fail "the sweep wrote no cases"
printf '%s\n' "{$H, \"axes\": [{\"key\": \"payload_kg\", \"values\": [0, 500]}]}" >other.json
"$B" sweep other.json --out "$W/sw" --quiet 2>"$W/err"; rc=$?
[ $rc = 2 ] || fail "another sweep into a sweep's directory: exit $rc"
[ "$(cat "$W/err")" = "bhlsim sweep: --out $W/sw: holds another sweep (other axes, combination or bases than other.json); nothing was written" ] ||
    fail "other sweep: $(cat "$W/err")"
# bhlsim run may not replace a sweep (it holds more than its marker lists)
"$B" run "$SC" --out "$W/sw" --quiet --no-plots 2>"$W/err"; rc=$?
[ $rc = 2 ] || fail "bhlsim run replaced a sweep directory (exit $rc)"
[ -f "$W/sw/sweep.db" ] || fail "the sweep directory is gone"
# the same sweep again: nothing to run, exit 0
before=$(ls -l --time-style=+%s.%N "$W/sw/cases/000000/out/summary.json")
"$B" sweep good.json --out "$W/sw" --quiet || fail "the same sweep again failed"
[ "$(ls -l --time-style=+%s.%N "$W/sw/cases/000000/out/summary.json")" = "$before" ] || fail "a finished case ran again"
# a user's file put into the sweep's directory makes it the user's
echo mine >"$W/sw/cases/000000/notes.txt"
"$B" sweep good.json --out "$W/sw" --quiet 2>"$W/err"; rc=$?
[ $rc = 2 ] || fail "a sweep directory holding a user's file was continued (exit $rc)"
[ "$(cat "$W/err")" = "bhlsim sweep: --out $W/sw: a bhlsim sweep output that also holds cases/000000/notes.txt, which bhlsim did not write; nothing was written" ] ||
    fail "user's file in a sweep: $(cat "$W/err")"
[ -f "$W/sw/cases/000000/notes.txt" ] || fail "the user's file is gone"

cd / && rm -rf "$W"
[ $fails = 0 ] && echo "test_sweep_cli: all passed" || echo "test_sweep_cli: $fails failed"
[ $fails = 0 ]
