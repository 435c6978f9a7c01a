#!/bin/sh
# size_expect.sh CODE STREAM REGEX [--make OUT IN SEDEXPR]... COMMAND...: runs COMMAND and checks
# that it exits with CODE and that STREAM (stdout or stderr) matches the extended regular
# expression REGEX. With CODE 2 (usage or input error) stdout must also be empty: bad input gives
# its error and no partial report. Each --make first writes OUT as IN edited by `sed -e SEDEXPR`
# (a broken config, profile or catalogue made from a good one). Used by tests/size.cmake.
code=$1
stream=$2
regex=$3
shift 3
while [ "$1" = --make ]; do
    sed -e "$4" "$3" >"$2" || exit 1
    if cmp -s "$2" "$3"; then
        echo "--make $2: the edit '$4' changed nothing in $3" >&2
        exit 1
    fi
    shift 4
done
out=$(mktemp) && err=$(mktemp) || exit 1
trap 'rm -f "$out" "$err"' EXIT
"$@" >"$out" 2>"$err"
rc=$?
fail=0
if [ "$rc" -ne "$code" ]; then
    echo "expected exit code $code, got $rc" >&2
    fail=1
fi
if [ "$stream" = stdout ]; then f=$out; else f=$err; fi
if ! grep -Eq -- "$regex" "$f"; then
    echo "expected $stream to match: $regex" >&2
    fail=1
fi
if [ "$code" -eq 2 ] && [ -s "$out" ]; then
    echo "expected no report on stdout with exit code 2" >&2
    fail=1
fi
if [ $fail -ne 0 ]; then
    echo "--- command: $*" >&2
    echo "--- stdout:" >&2
    head -20 "$out" >&2
    echo "--- stderr:" >&2
    head -20 "$err" >&2
fi
exit $fail
