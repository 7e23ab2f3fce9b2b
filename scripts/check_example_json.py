"""Checks that an example's --json output has the given dotted keys (a number indexes a list),
all finite numbers (or arrays of them, nested). Usage: python3 check_example_json.py FILE KEY [KEY ...]"""
import json
import math
import sys


def get(obj, dotted):
    for part in dotted.split("."):
        if isinstance(obj, list) and part.isdigit() and int(part) < len(obj):
            obj = obj[int(part)]
        elif isinstance(obj, dict) and part in obj:
            obj = obj[part]
        else:
            raise KeyError(dotted)
    return obj


def finite(x):
    if isinstance(x, list):
        return len(x) > 0 and all(finite(v) for v in x)
    return isinstance(x, (int, float)) and math.isfinite(x)


def main():
    path, keys = sys.argv[1], sys.argv[2:]
    with open(path) as f:
        doc = json.load(f)
    bad = []
    for k in keys:
        try:
            if not finite(get(doc, k)):
                bad.append(f"{k}: not finite numbers")
        except KeyError:
            bad.append(f"{k}: missing")
    if bad:
        print(f"{path}: " + "; ".join(bad), file=sys.stderr)
        sys.exit(1)
    print(f"{path}: {len(keys)} keys present and finite")


if __name__ == "__main__":
    main()
