#!/bin/sh
# Replay this counterexample: the planner's answer, then the property on it.
cd "$(dirname "$0")"
peisplan plan --domain domain.dom --state state.state --goal '(task pippi)' --all --format text
peisplan verify --replay . --property theorem_4_2_completeness
