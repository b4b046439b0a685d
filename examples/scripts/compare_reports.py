#!/usr/bin/env python3
"""Compares campaign reports trial by trial: `compare_reports.py OLD.json NEW.json ...`
(pairs). Every field of the old report's records must be the same in the new
one (floats to the 6 decimals the oldest reports carried); fields the new
report adds are ignored. Exits 1 when a record differs, so that a refactoring
can be shown to change no trial:

    cargo run --release --example monte_carlo -- --trials 500 --faults --no-deadline --json new.json
"""
import json
import sys


def differs(old, new):
    for key, v in old.items():
        w = new.get(key)
        if isinstance(v, float) and isinstance(w, float):
            if abs(v - w) > 5e-7:
                return key
        elif v != w:
            return key
    return None


def main(paths):
    if len(paths) % 2:
        sys.exit("give pairs: OLD.json NEW.json ...")
    failed = False
    for old_path, new_path in zip(paths[::2], paths[1::2]):
        old = json.load(open(old_path))["records"]
        new = json.load(open(new_path))["records"]
        diff = [(a["seed"], differs(a, b)) for a, b in zip(old, new) if differs(a, b)]
        outcomes = sum(a["outcome"] != b["outcome"] for a, b in zip(old, new))
        print(f"{new_path}: {len(old)} / {len(new)} trials, {len(diff)} records and "
              f"{outcomes} outcomes differ {diff[:5]}")
        failed |= bool(diff) or len(old) != len(new)
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main(sys.argv[1:])
