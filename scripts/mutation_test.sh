#!/usr/bin/env bash
# Mutation testing (docs/testing.md, "Mutation testing"): applies each of a list of small physics mistakes
# (scripts/mutation_test.py: file, exact original text, replacement) one at a time to a copy of the working tree,
# rebuilds it incrementally and runs the tests; one line per mutant: killed by which tests, or survived.
# Not part of CI or the default ctest run.
#
#   scripts/mutation_test.sh [--subset] [--only REGEX] [--list] [--work DIR] [--jobs N] [--report FILE]
#     --subset   each mutant's own ctest -R regex (minutes per mutant), a survivor then the whole default suite;
#                without it every mutant runs the whole default suite (~4 min each on 2 cores)
#     --work     scratch directory, default /tmp/swirl_mutant (the copy and its build; the tree is not touched)
#
# Exit status: 0 when every mutant was killed, 1 when one survived.
set -euo pipefail
cd "$(dirname "$0")/.."
exec python3 scripts/mutation_test.py "$@"
