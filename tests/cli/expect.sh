#!/bin/sh
# expect.sh STATUS PATTERN COMMAND...: runs COMMAND, passes when it exits with STATUS and its
# output (stdout and stderr together) matches the extended regular expression PATTERN.
status=$1; pattern=$2; shift 2
out=$("$@" 2>&1); got=$?
printf '%s\n' "$out"
if [ "$got" -ne "$status" ]; then echo "expected exit status $status, got $got"; exit 1; fi
if ! printf '%s\n' "$out" | grep -Eq -- "$pattern"; then echo "output does not match: $pattern"; exit 1; fi
exit 0
