"""Every JSON key the cedar command line prints is named in docs/cli.md (common rule of the
project; docs/cli.md "JSON summaries").

    /usr/bin/python3 tests/cli/json_keys_test.py CEDAR_BINARY SOURCE_DIR

Runs every command that has --json (scene, make of a scene and of a mesh, streamed or not, info,
dump, check, convert, render, mesh in its plain, --no-check, --certify, --self-intersections and
--adaptive forms, csg, offset, shell, slice) on small inputs in a temporary directory, collects
every object key of what each printed (recursively; keys that are numbers, such as a histogram's
values, are data), and fails naming each key, with the command that printed it, that is not a
word of a code span (`...`) of docs/cli.md. It also fails when a command does not print one JSON
object, so that a command it names cannot silently drop out.
"""
import json
import os
import re
import subprocess
import sys
import tempfile


def code_words(markdown):
    """The identifiers inside `code spans` of a markdown text (one or more backticks)."""
    words = set()
    for m in re.finditer(r"(`+)(.+?)\1", markdown, re.S):
        words.update(re.findall(r"[A-Za-z_][A-Za-z0-9_]*", m.group(2)))
    return words


def keys_of(value, out):
    if isinstance(value, dict):
        for k, v in value.items():
            if not re.fullmatch(r"-?[0-9]+", k):
                out.add(k)
            keys_of(v, out)
    elif isinstance(value, list):
        for v in value:
            keys_of(v, out)


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    cedar, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    with open(os.path.join(source, "docs", "cli.md"), encoding="utf-8") as f:
        documented = code_words(f.read())
    ex = os.path.join(source, "examples")
    ball, disk, stl = (os.path.join(ex, n) for n in ("ball.json", "disk.json", "bracket.stl"))
    failures = []
    with tempfile.TemporaryDirectory(prefix="cedar_json_keys_") as tmp:

        def run(args, expect_json=True):
            p = subprocess.run([cedar] + args, cwd=tmp, capture_output=True, text=True,
                               encoding="utf-8")
            if p.returncode != 0:
                failures.append(f"cedar {' '.join(args)}: exit {p.returncode}: {p.stderr.strip()}")
                return None
            if not expect_json:
                return None
            try:
                return json.loads(p.stdout)
            except json.JSONDecodeError as e:
                failures.append(f"cedar {' '.join(args)}: not one JSON object ({e}): {p.stdout[:200]}")
                return None

        # Inputs: 3-D CDR, TIR and BIR of the test ball, a 2-D CDR of the disk, a wide-band CDR.
        run(["make", ball, "--res", "2", "-o", "b.cedar"], False)
        run(["make", ball, "--res", "2", "--kind", "tir", "-o", "t.cedar"], False)
        run(["make", ball, "--res", "2", "--kind", "bir", "-o", "bir.cedar"], False)
        run(["make", disk, "--res", "2", "-o", "d.cedar"], False)
        run(["make", ball, "--res", "2", "--delta", "3", "-o", "w.cedar"], False)
        # The test ball as a union of two copies of itself: a scene whose distance is only a
        # bound, so that check's tightness is undecided and carries its note.
        with open(os.path.join(tmp, "weak.json"), "w", encoding="utf-8") as f:
            b = {"ball": {"center": [8, 8, 8], "radius": 5}}
            json.dump({"dimension": 3, "shape": {"union": [b, b]}}, f)

        commands = [
            ["scene", ball, "--json"],
            ["scene", disk, "--json"],
            ["make", ball, "--res", "2", "-o", "m.cedar", "--json"],
            ["make", ball, "--res", "2", "--kind", "tir", "-o", "mt.cedar", "--json"],
            ["make", ball, "--res", "2", "--stream", "-o", "ms.cedar", "--json"],
            ["make", stl, "--res", "1", "-o", "mm.cedar", "--json"],
            ["make", stl, "--res", "1", "--stream", "-o", "mms.cedar", "--json"],
            ["make", stl, "--res", "1", "--thicken", "0.5", "-o", "mmt.cedar", "--json"],
            ["info", "b.cedar", "--json"],
            ["info", "bir.cedar", "--json", "--histogram"],
            ["dump", "d.cedar", "--json"],
            ["dump", "b.cedar", "--json", "--region", "10,10,10,12,12,12"],
            ["check", "b.cedar", "--json"],
            ["check", "b.cedar", "--shape", ball, "--json"],
            ["check", "b.cedar", "--shape", "weak.json", "--json"],
            ["check", "mm.cedar", "--shape", stl, "--json"],
            ["convert", "b.cedar", "-o", "b.nrrd", "--json"],
            ["convert", "t.cedar", "-o", "c.cedar", "--to", "cdr", "--json"],
            ["render", "b.cedar", "-o", "b.png", "--json"],
            ["mesh", "b.cedar", "-o", "b.stl", "--json"],
            ["mesh", "d.cedar", "-o", "d.svg", "--json"],
            ["mesh", "b.cedar", "-o", "b.ply", "--json", "--no-check"],
            ["mesh", "b.cedar", "-o", "b.obj", "--json", "--self-intersections"],
            ["mesh", "b.cedar", "-o", "bc.stl", "--json", "--certify"],
            ["mesh", "b.cedar", "-o", "ba.stl", "--json", "--adaptive"],
            ["csg", "union", "b.cedar", "w.cedar", "-o", "u.cedar", "--json"],
            ["csg", "complement", "bir.cedar", "-o", "cb.cedar", "--json"],
            ["offset", "w.cedar", "--by", "0.5", "-o", "o.cedar", "--json"],
            ["shell", "w.cedar", "--thickness", "1", "--drain", "8,8,8,2", "-o", "s.cedar", "--json"],
            ["slice", "b.cedar", "--layer", "2", "-o", "l.svg", "--json"],
        ]
        seen = {}
        for args in commands:
            got = run(args)
            if got is None:
                continue
            if not isinstance(got, dict):
                failures.append(f"cedar {' '.join(args)}: prints {type(got).__name__}, not an object")
                continue
            keys = set()
            keys_of(got, keys)
            for k in keys:
                seen.setdefault(k, " ".join(args[:1] + [a for a in args[1:] if a.startswith("--")]))
        missing = sorted(k for k in seen if k not in documented)
        for k in missing:
            failures.append(f"key '{k}' (printed by cedar {seen[k]}) is not named in docs/cli.md")
        print(f"{len(commands)} commands, {len(seen)} distinct keys, {len(missing)} not in docs/cli.md")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
