#!/usr/bin/env python3
"""Writes the C++ of nasrl's documentation into a folder, for tests/docs/CMakeLists.txt.

    extract_snippets.py OUT README.md docs/guide/*.md

OUT/readme_tour.cpp is the README's first ```cpp block (the quick tour); OUT/<page>_<k>.cpp is
the k-th ```cpp block of a page that is a whole program (its own #include lines and an
`int main(`). Fragments are not written: they compile only inside a program.
"""
import re
import sys
from pathlib import Path

BLOCK = re.compile(r"^```cpp\n(.*?)^```", re.MULTILINE | re.DOTALL)


def main(out, pages):
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    snippets = {}
    for page in map(Path, pages):
        blocks = BLOCK.findall(page.read_text())
        if page.name == "README.md":
            if not blocks:
                sys.exit(f"extract_snippets: {page} has no ```cpp block, expected the quick tour")
            snippets["readme_tour.cpp"] = blocks[0]
        for k, block in enumerate(blocks):
            if is_program(block) and not (page.name == "README.md" and k == 0):
                snippets[f"{page.stem}_{k}.cpp"] = block
    for name, text in snippets.items():
        write_if_changed(out / name, text)
    for stale in out.glob("*.cpp"):  # a block that left the docs leaves the build
        if stale.name not in snippets:
            stale.unlink()
    print(";".join(sorted(snippets)), end="")


def is_program(block):
    """A whole program: its own includes and a main (a block that goes on from an earlier one of
    its page, with a main but no includes, is a fragment)."""
    return "int main(" in block and re.search(r"^#include ", block, re.MULTILINE) is not None


def write_if_changed(path, text):
    """Unchanged snippets keep their time stamp, so they are not compiled again."""
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


if __name__ == "__main__":
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2:])
