#!/bin/sh
# Replay this counterexample: the planner's answer, then the property on it.
# A MODULE:CALLABLE under test is imported from the directory this is run from.
export PYTHONPATH="$(pwd)${PYTHONPATH:+:$PYTHONPATH}"
cd "$(dirname "$0")"
peisplan plan --domain domain.dom --state state.state --task '(and (loc r1 = l2) (loc r2 = l2))' --configs-per-action all --max-length 3 --parallel --format text
peisplan verify --replay . --property section_6_5_merged_schedule
