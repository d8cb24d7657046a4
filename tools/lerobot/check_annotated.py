#!/usr/bin/env python3
"""Checks an annotated copy of a LeRobot dataset against the original, with pyarrow.

Every data file of the original must be in the copy with the same columns, types, values and
schema metadata, plus a non-null string column `skill` naming a skill for every frame; every
other file must be byte for byte the same, except `meta/info.json`, which must only gain the
`skill` feature. Prints a JSON summary (files, frames, each episode's skill sequence) and
exits 0, or prints what differs and exits 1.

    check_annotated.py ORIGINAL COPY
"""

import json
import pathlib
import sys

import pyarrow as pa
import pyarrow.parquet as pq

SKILLS = {"move", "press", "slide", "contour", "peg_in_hole", "user", "pick", "place",
          "open_gripper", "close_gripper"}


def fail(message):
    print(f"check_annotated: {message}", file=sys.stderr)
    sys.exit(1)


def main():
    original, copy = map(pathlib.Path, sys.argv[1:3])
    frames, sequences = 0, {}
    data_files = sorted(original.glob("data/chunk-*/*.parquet"))
    for path in data_files:
        relative = path.relative_to(original)
        before = pq.read_table(path)
        after = pq.read_table(copy / relative)
        if after.column_names != before.column_names + ["skill"]:
            fail(f"{relative}: columns {after.column_names}, expected {before.column_names} + skill")
        for name in before.column_names:
            if not after.column(name).equals(before.column(name)):
                fail(f"{relative}: column {name} changed")
        if (after.schema.metadata or {}).get(b"huggingface") != (before.schema.metadata or {}).get(b"huggingface"):
            fail(f"{relative}: the schema's metadata changed")
        skill = after.column("skill")
        if not pa.types.is_string(skill.type) or skill.null_count:
            fail(f"{relative}: skill is {skill.type} with {skill.null_count} nulls")
        unknown = set(skill.to_pylist()) - SKILLS
        if unknown:
            fail(f"{relative}: unknown skills {unknown}")
        frames += after.num_rows
        for episode, label in zip(after.column("episode_index").to_pylist(), skill.to_pylist()):
            sequence = sequences.setdefault(str(episode), [])
            if not sequence or sequence[-1] != label:
                sequence.append(label)
    for path in sorted(p for p in original.rglob("*") if p.is_file() and p not in data_files):
        relative = path.relative_to(original)
        if relative == pathlib.Path("meta/info.json"):
            before = json.loads(path.read_text())
            after = json.loads((copy / relative).read_text())
            added = after["features"].pop("skill", None)
            if added != {"dtype": "string", "shape": [1], "names": None} or after != before:
                fail("meta/info.json changed beyond declaring the skill feature")
        elif (copy / relative).read_bytes() != path.read_bytes():
            fail(f"{relative} differs")
    print(json.dumps({"files": len(data_files), "frames": frames, "sequences": sequences}))


if __name__ == "__main__":
    main()
