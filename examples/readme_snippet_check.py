"""README.md's library example must be examples/readme_pipeline.cpp's body.

Usage: readme_snippet_check.py README.md readme_pipeline.cpp. Compares the lines between
"// README begin" and "// README end" in the .cpp (leading indentation removed) with the body of
the README's ```cpp block that follows the marker "<!-- readme_pipeline.cpp -->". Exit 1 with a
diff when they differ, so the README cannot drift from the program the suite builds and runs.
"""
import difflib
import sys


def cpp_body(path):
    lines = open(path, encoding="utf-8").read().splitlines()
    begin = next(i for i, l in enumerate(lines) if l.strip() == "// README begin")
    end = next(i for i, l in enumerate(lines) if l.strip() == "// README end")
    body = lines[begin + 1:end]
    indent = min(len(l) - len(l.lstrip()) for l in body if l.strip())
    return [l[indent:] for l in body]


def readme_body(path):
    lines = open(path, encoding="utf-8").read().splitlines()
    marker = next(i for i, l in enumerate(lines) if l.strip() == "<!-- readme_pipeline.cpp -->")
    start = next(i for i in range(marker, len(lines)) if lines[i].startswith("```cpp"))
    stop = next(i for i in range(start + 1, len(lines)) if lines[i].startswith("```"))
    return lines[start + 1:stop]


def main():
    readme, cpp = readme_body(sys.argv[1]), cpp_body(sys.argv[2])
    if readme != cpp:
        sys.stdout.writelines(difflib.unified_diff(
            [l + "\n" for l in cpp], [l + "\n" for l in readme], sys.argv[2], sys.argv[1]))
        print("README.md's snippet differs from readme_pipeline.cpp (see the diff above)")
        return 1
    print(f"README snippet = readme_pipeline.cpp body ({len(cpp)} lines)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
