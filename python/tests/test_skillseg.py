"""The Python package against the library and the CLI: online equals offline, data frames
round-trip, errors carry the CLI's messages, and programs equal `skillseg segment --json`."""

import json

import numpy as np
import pandas as pd
import pytest

import skillseg


def push_all(recognizer, demo):
    """Pushes every sample of `demo`; returns the events of every push and of finish()."""
    events = []
    for sample in demo.samples():
        events.extend(recognizer.push(*sample))
    events.extend(recognizer.finish())
    return events


def test_online_pushes_from_python_give_the_offline_program(model, held_out):
    demo = skillseg.read(held_out)
    offline = model.recognize(demo)
    events = push_all(model.online(), demo)
    finalized = [
        segment
        for event in events
        if isinstance(event, skillseg.Event.Finalized)
        for segment in event.segments
    ]
    assert len(offline) > 3
    assert finalized == offline.segments
    assert not any(isinstance(e, skillseg.Event.Rejected) for e in events)
    # The stream went through every stage of Fig. 4 on the way.
    assert any(isinstance(e, skillseg.Event.Preliminary) for e in events)
    assert any(isinstance(e, skillseg.Event.GripperMoving) for e in events)
    assert all(s.stage == "final" for s in finalized)


def test_program_equals_what_the_cli_prints(model, model_path, held_out, cli):
    for mode in ["combined", "symbolic", "window"]:
        printed = cli("segment", held_out, "--model", model_path, "--mode", mode, "--json")
        program = model.recognize(held_out, mode=mode)
        assert printed.stdout == program.to_json() + "\n", mode
        assert skillseg.TaskProgram.from_json(printed.stdout) == program


def test_program_parts_and_data_frame(model, held_out):
    program = model.recognize(skillseg.read(held_out))
    as_dict = json.loads(program.to_json())
    assert as_dict == program.to_dict()
    assert as_dict["schema_version"] == 2
    frame = program.to_dataframe()
    assert list(frame["label"]) == program.sequence
    assert len(frame) == len(program.segments)
    first, last = program.segments[0], program.segments[-1]
    assert first.start_index == 0 and last.end_index == len(skillseg.read(held_out))
    for segment, row in zip(program.segments, frame.itertuples()):
        assert row.start == segment.start and row.end_index == segment.end_index
        assert row.peak_force == segment.parameters["peak_force"]
        assert row.start_position_z == segment.parameters["start_position"][2]
        if segment.novelty is None:
            assert np.isnan(row.novelty)
        else:
            assert row.novelty == segment.novelty


def test_data_frame_round_trip_keeps_every_value(held_out, model):
    demo = skillseg.read(held_out)
    frame = demo.to_dataframe()
    assert list(frame.columns)[:3] == ["time", "pos_x", "pos_y"]
    assert frame.columns[-1] == "label"
    again = skillseg.Demonstration.from_dataframe(frame)
    for name, values in demo.to_arrays().items():
        if name == "labels":
            assert again.labels == values
        else:
            np.testing.assert_array_equal(again.to_arrays()[name], values)
    # pandas reading the CSV file gives the same demonstration as skillseg's reader.
    from_pandas = skillseg.Demonstration.from_dataframe(pd.read_csv(held_out))
    read = skillseg.read(held_out)
    for name, values in read.to_arrays().items():
        if name != "labels":
            np.testing.assert_array_equal(from_pandas.to_arrays()[name], values)
    assert model.recognize(pd.read_csv(held_out)) == model.recognize(read)


def test_arrays_are_read_in_place_whatever_their_strides(held_out):
    demo = skillseg.read(held_out)
    arrays = demo.to_arrays()
    n = len(demo)
    # Every pose column inside one wider Fortran-ordered block: strided views, no copies.
    block = np.asfortranarray(
        np.hstack([arrays["position"], np.zeros((n, 1)), arrays["orientation"]])
    )
    again = skillseg.Demonstration.from_arrays(
        arrays["time"],
        block[:, :3],
        block[:, 4:],
        arrays["force"],
        arrays["torque"],
        arrays["gripper_width"],
        arrays["gripper_state"],
        labels=arrays["labels"],
    )
    for name, values in arrays.items():
        if name != "labels":
            np.testing.assert_array_equal(again.to_arrays()[name], values)
    assert again.labels == arrays["labels"]
    # Lists and float32 are converted.
    small = skillseg.Demonstration.from_arrays(
        [0.0, 0.02], [[0, 0, 0.5]] * 2, np.array([[1, 0, 0, 0]] * 2, dtype=np.float32),
        [[0, 0, 0]] * 2, [[0, 0, 0]] * 2, [0.08, 0.08], [-1, -1],
    )
    assert len(small) == 2 and small.labels is None


def test_bad_arrays_and_frames_name_sample_and_column(held_out):
    arrays = skillseg.read(held_out).to_arrays()
    force = arrays["force"].copy()
    force[5, 1] = np.nan
    args = dict(arrays, force=force)
    labels = args.pop("labels")
    with pytest.raises(skillseg.SkillsegError, match=r"^arrays: sample 5: column force_y: `NaN` is not a finite number$"):
        skillseg.Demonstration.from_arrays(**args, labels=labels)
    time = arrays["time"].copy()
    time[9] = time[8]
    with pytest.raises(skillseg.SkillsegError, match=r"sample 9: column time: time .* is not after the previous sample's time"):
        skillseg.Demonstration.from_arrays(**dict(args, force=arrays["force"], time=time))
    with pytest.raises(skillseg.SkillsegError, match=r"position must have shape \(\d+, 3\), not \(\d+, 2\)"):
        skillseg.Demonstration.from_arrays(**dict(args, force=arrays["force"], position=arrays["position"][:, :2]))
    state = arrays["gripper_state"].astype(float)
    state[3] = 2
    with pytest.raises(skillseg.SkillsegError, match=r"sample 3: column gripper_state: `2` is not a gripper state"):
        skillseg.Demonstration.from_arrays(**dict(args, force=arrays["force"], gripper_state=state))
    bad_labels = list(labels)
    bad_labels[4] = "wipe"
    with pytest.raises(skillseg.SkillsegError, match=r"sample 4: column label: unknown label `wipe`"):
        skillseg.Demonstration.from_arrays(**dict(args, force=arrays["force"]), labels=bad_labels)

    frame = skillseg.read(held_out).to_dataframe()
    with pytest.raises(skillseg.SkillsegError, match=r"^DataFrame: header is missing column\(s\) `torque_z`$"):
        skillseg.Demonstration.from_dataframe(frame.drop(columns=["torque_z"]))
    frame.loc[7, "quat_w"] = 0.5
    with pytest.raises(skillseg.SkillsegError, match=r"^DataFrame: sample 7: column quat_w..quat_z: quaternion length"):
        skillseg.Demonstration.from_dataframe(frame)


def test_file_errors_are_the_cli_messages(tmp_path, model_path, held_out, cli):
    lines = held_out.read_text().splitlines()
    fields = lines[3].split(",")
    fields[4] = "0.5"  # quat_w
    lines[3] = ",".join(fields)
    bad = tmp_path / "bad.csv"
    bad.write_text("\n".join(lines) + "\n")
    missing = tmp_path / "missing.csv"
    not_a_model = tmp_path / "not-a-model.json"
    not_a_model.write_text('{"format": "something-else", "version": 1}')
    cases = [
        (lambda: skillseg.read(bad), ["segment", bad, "--model", model_path]),
        (lambda: skillseg.read(missing), ["segment", missing, "--model", model_path]),
        (lambda: skillseg.Model.load(not_a_model), ["segment", held_out, "--model", not_a_model]),
    ]
    for python, arguments in cases:
        with pytest.raises(skillseg.SkillsegError) as raised:
            python()
        printed = cli(*arguments, check=False)
        assert printed.returncode == 2
        assert printed.stderr.strip().splitlines()[-1] == f"error: {raised.value}"
    assert str(bad) + ":4: column quat_w..quat_z: quaternion length" in str(
        pytest.raises(skillseg.SkillsegError, skillseg.read, bad).value
    )


def test_bad_calls_raise_clear_errors(model, data_dir, held_out):
    with pytest.raises(skillseg.SkillsegError, match="unknown setting `symbolic.no_such_setting`"):
        skillseg.train(data_dir, symbolic={"no_such_setting": 1})
    with pytest.raises(skillseg.SkillsegError, match="mode must be symbolic, window or combined"):
        model.recognize(held_out, mode="everything")
    with pytest.raises(skillseg.SkillsegError, match="is not a gripper state"):
        model.online().push(0.0, [0, 0, 0], [1, 0, 0, 0], [0, 0, 0], [0, 0, 0], 0.0, 2)
    with pytest.raises(TypeError):
        model.recognize(42)
    # A sample the recogniser cannot use is an event, not an exception: the stream goes on.
    rec = model.online()
    rec.push(0.0, [0, 0, 0], [1, 0, 0, 0], [0, 0, 0], [0, 0, 0], 0.0, -1)
    events = rec.push(0.0, [0, 0, 0], [1, 0, 0, 0], [0, 0, 0], [0, 0, 0], 0.0, -1)
    assert len(events) == 1 and isinstance(events[0], skillseg.Event.Rejected)
    assert events[0].index == 1 and "time" in events[0].reason
    assert rec.accepted == 1


def test_saved_model_loads_and_recognises_the_same(model, model_path, held_out):
    loaded = skillseg.Model.load(model_path)
    assert loaded.trained_on == model.trained_on
    assert loaded.params == model.params
    assert loaded.recognize(held_out) == model.recognize(held_out)


def test_evaluate_gives_the_cli_metrics(model, model_path, data_dir, cli):
    metrics = skillseg.evaluate(data_dir, model, users=[2])
    assert metrics["files"] == len(list(data_dir.glob("user2-*.csv")))
    combined = metrics["recognisers"]["combined"]
    assert 0.8 < combined["C"] <= 1.0
    assert set(metrics["recognisers"]) == {"symbolic", "window", "combined"}
    assert len(metrics["per_file"]) == metrics["files"]
    printed = cli("evaluate", "--data", data_dir, "--users", "2", "--model", model_path).stdout
    for name, values in metrics["recognisers"].items():
        line = next(l for l in printed.splitlines() if l.split()[:1] == [name])
        assert line.split()[1:3] == [f"{values['C']:.3f}", f"{values['line_f1']:.3f}"], line


def test_simulate_writes_what_the_manifest_lists(tmp_path):
    manifest = skillseg.simulate(tmp_path, users=1, kinds=["stamping"], families=["bench"], seed=3)
    files = [entry["file"] for entry in manifest["files"]]
    assert files and all((tmp_path / f).is_file() for f in files)
    demo = skillseg.read(tmp_path / files[0])
    assert demo.labels is not None and len(demo) == manifest["files"][0]["samples"]
    again = skillseg.simulate(tmp_path / "again", users=1, kinds=["stamping"], families=["bench"], seed=3)
    assert (tmp_path / "again" / files[0]).read_bytes() == (tmp_path / files[0]).read_bytes()
    assert again["files"] == manifest["files"]
