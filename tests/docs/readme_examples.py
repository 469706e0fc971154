#!/usr/bin/env python3
"""Runs every command example of README.md (the doc test, CTest `readme_examples`).

Every fenced block opened with ```sh is extracted in file order and run with
bash (-e -o pipefail) in one fresh temporary folder that holds a link `data`
to the repository's data/ and, beside it, a link `../shared` to the
repository's ../shared, so that the README's relative paths work. `trnsim`
and `./build/release/apps/trnsim` run the trnsim binary under test. A block
fails the test when any of its commands exits non-zero.

Markers (an HTML comment on the line just before the opening fence):
  <!-- doc-test: check-only -->   not run; its commands are checked instead:
      every `cmake --preset P` / `cmake --build --preset P` names a preset of
      CMakePresets.json, every `--target T` a target of the build, every
      `bash FILE` an existing file, every `./build/<preset>/...` path the
      preset's binary folder, every `ctest --test-dir D` a preset's folder.
  <!-- doc-test: setup COMMAND -->  runs COMMAND (bash) before the block, in
      the same folder (e.g. to write an input file the example reads).
A block that names ../shared/data is skipped, with a message, when that data
is absent. Blocks of other languages (```yaml, ```text) are not run.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

FENCE = re.compile(r"^```sh\s*$")
MARK = re.compile(r"^<!--\s*doc-test:\s*(check-only|setup)\s*(.*?)\s*-->\s*$")


def extract_blocks(text):
    """[(line, marks, body)]: marks are (kind, argument) from the comments above."""
    lines = text.split("\n")
    blocks, i = [], 0
    while i < len(lines):
        if FENCE.match(lines[i]):
            marks, k = [], i - 1
            while k >= 0 and MARK.match(lines[k]):
                m = MARK.match(lines[k])
                marks.insert(0, (m.group(1), m.group(2)))
                k -= 1
            j = i + 1
            while j < len(lines) and not lines[j].startswith("```"):
                j += 1
            blocks.append((i + 1, marks, "\n".join(lines[i + 1:j])))
            i = j + 1
        else:
            i += 1
    return blocks


def check_only(body, source_dir, build_dir):
    """Errors (strings) of a check-only block."""
    errors = []
    with open(os.path.join(source_dir, "CMakePresets.json")) as f:
        presets = json.load(f)
    configure = {p["name"]: p for p in presets["configurePresets"]}
    build = {p["name"] for p in presets["buildPresets"]}
    folders = {p["binaryDir"].replace("${sourceDir}/", "") for p in configure.values()}
    targets = subprocess.run(["cmake", "--build", build_dir, "--target", "help"],
                             capture_output=True, text=True).stdout
    target_names = {line.split(":")[0].strip() for line in targets.splitlines() if ":" in line}
    for m in re.finditer(r"cmake --build --preset (\S+)", body):
        if m.group(1) not in build:
            errors.append(f"no build preset '{m.group(1)}'")
    for m in re.finditer(r"cmake --preset (\S+)", body):
        if m.group(1) not in configure:
            errors.append(f"no configure preset '{m.group(1)}'")
    for m in re.finditer(r"--target ((?:[\w.-]+ ?)+)", body):
        for t in m.group(1).split():
            if t not in target_names:
                errors.append(f"no build target '{t}'")
    for m in re.finditer(r"\bbash (\S+)", body):
        if not os.path.isfile(os.path.join(source_dir, m.group(1))):
            errors.append(f"no file '{m.group(1)}'")
    for m in re.finditer(r"\./(build/[\w-]+)/", body):
        if m.group(1) not in folders:
            errors.append(f"'{m.group(1)}' is no preset's binary folder")
    for m in re.finditer(r"ctest --test-dir (\S+)", body):
        if m.group(1) not in folders:
            errors.append(f"ctest folder '{m.group(1)}' is no preset's binary folder")
    return errors


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--readme", required=True)
    ap.add_argument("--cli", required=True, help="the trnsim binary")
    ap.add_argument("--source-dir", required=True)
    ap.add_argument("--build-dir", required=True)
    ap.add_argument("--list", action="store_true", help="list the blocks and exit")
    a = ap.parse_args()
    with open(a.readme) as f:
        blocks = extract_blocks(f.read())
    if a.list:
        for line, marks, body in blocks:
            print(f"README.md:{line} {marks}\n{body}\n")
        return 0
    shared = os.path.normpath(os.path.join(a.source_dir, "..", "shared"))
    have_shared_data = os.path.isdir(os.path.join(shared, "data"))
    root = tempfile.mkdtemp(prefix="trnsim_readme_")
    work = os.path.join(root, "work")
    os.makedirs(work)
    os.symlink(os.path.join(a.source_dir, "data"), os.path.join(work, "data"))
    if os.path.isdir(shared):
        os.symlink(shared, os.path.join(root, "shared"))
    # `trnsim` on PATH (a link to the binary under test), so that commands
    # that start it themselves (mpirun) find it too.
    bin_dir = os.path.join(root, "bin")
    os.makedirs(bin_dir)
    os.symlink(os.path.abspath(a.cli), os.path.join(bin_dir, "trnsim"))
    env = dict(os.environ, PATH=bin_dir + os.pathsep + os.environ.get("PATH", ""))
    prelude = "set -e -o pipefail\n"
    failures, ran, checked, skipped = [], 0, 0, 0
    for line, marks, body in blocks:
        kinds = [k for k, _ in marks]
        where = f"README.md:{line}"
        if "check-only" in kinds:
            errors = check_only(body, a.source_dir, a.build_dir)
            failures += [f"{where}: {e}" for e in errors]
            checked += 1
            continue
        if "../shared/data" in body and not have_shared_data:
            print(f"{where}: skipped: ../shared/data is absent")
            skipped += 1
            continue
        script = body.replace("./build/release/apps/trnsim", "trnsim")
        setup = "\n".join(arg for k, arg in marks if k == "setup")
        print(f"{where}: running\n{script}", flush=True)
        start = time.monotonic()
        r = subprocess.run(["bash", "-c", prelude + setup + "\n" + script], cwd=work,
                           capture_output=True, text=True, env=env)
        print(f"{where}: exit {r.returncode} in {time.monotonic() - start:.1f} s", flush=True)
        ran += 1
        if r.returncode != 0:
            failures.append(f"{where}: exit {r.returncode}\n{r.stdout[-3000:]}{r.stderr[-3000:]}")
    print(f"{ran} blocks run, {checked} checked, {skipped} skipped, {len(failures)} failed")
    for f in failures:
        print("FAILED " + f, file=sys.stderr)
    if ran + checked == 0:
        print("no ```sh block found", file=sys.stderr)
        return 1
    if failures:
        print(f"outputs kept in {work}", file=sys.stderr)
        return 1
    shutil.rmtree(root, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
