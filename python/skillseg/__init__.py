"""skillseg: skill recognition in kinesthetic teaching recordings, offline and online.

Eiband et al., "Online task segmentation by merging symbolic and data-driven skill
recognition during kinesthetic teaching", as a Python package over the same Rust library as
the ``skillseg`` command-line tool, giving the same results and the same error messages.

    import skillseg
    model = skillseg.Model.default()            # trained once, cached (shared with the CLI)
    demo = skillseg.read("demo.csv")            # CSV v1 or a rosbag2 bag
    program = model.recognize(demo)             # == `skillseg segment demo.csv --json`
    print(program.sequence, program.to_dataframe())

    rec = model.online()
    for event in rec.push(t, position, orientation, force, torque, width, state):
        if isinstance(event, skillseg.Event.Finalized):
            print(event.segments)

Errors raise :class:`SkillsegError` (a ``ValueError``) with the CLI's message: file, line or
sample, column and problem.
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Iterable, Optional, Sequence, Union

from ._skillseg import (
    Demonstration,
    Event,
    Model,
    OnlineRecognizer,
    Segment,
    SkillsegError,
    TaskProgram,
    read,
)
from . import _skillseg

__all__ = [
    "Demonstration",
    "Event",
    "Model",
    "OnlineRecognizer",
    "Segment",
    "SkillsegError",
    "TaskProgram",
    "evaluate",
    "read",
    "simulate",
    "train",
]

PathLike = Union[str, "os.PathLike[str]"]
Data = Union[PathLike, Demonstration, Iterable[Union[PathLike, Demonstration]]]


def train(
    data: Data,
    *,
    users: Optional[Sequence[int]] = None,
    search: str = "exact",
    features: Optional[str] = None,
    **settings: Any,
) -> Model:
    """Trains a recogniser on labelled demonstrations, as ``skillseg train`` does.

    ``data``: paths (CSV v1 files, bags, directories of them) and ``Demonstration`` objects.
    ``users``: only these users' files of a directory (needs its ``manifest.json``).
    ``search``: ``"exact"`` (default) or ``"paper"``. ``features``: ``"transfer"``,
    ``"paper"`` or feature groups joined by ``+``. Any other keyword changes a setting, nested
    as the ``params`` object of a model file (``skillseg train --params``), e.g.
    ``train(paths, symbolic={"force_threshold_n": 8.0})``; an unknown setting is an error
    naming it. The GIL is released while training.
    """
    return _skillseg.train_model(
        data,
        users=None if users is None else list(users),
        search=search,
        features=features,
        settings=json.dumps(settings) if settings else None,
    )


def simulate(
    out_dir: PathLike,
    *,
    users: int = 6,
    kinds: Sequence[str] = ("batches", "stamping", "assembly", "random"),
    families: Sequence[str] = ("bench", "precision", "snap", "surface"),
    rate: Union[float, str] = 50,
    seed: int = 42,
    gzip: bool = False,
) -> Dict[str, Any]:
    """Writes simulated, labelled demonstrations and ``manifest.json`` to ``out_dir``, as
    ``skillseg simulate`` does, and returns the manifest as a dict.

    ``rate``: Hz (20 to 2000), ``"random"`` (50 Hz to 1 kHz per file) or ``"LOW..HIGH"``. The
    same seed gives the same data, bit for bit.
    """
    text = _skillseg.simulate_json(
        os.fspath(out_dir),
        users,
        ",".join(kinds),
        ",".join(families),
        str(rate),
        seed,
        gzip,
    )
    return json.loads(text)


def evaluate(
    data: Data,
    model: Optional[Model] = None,
    *,
    users: Optional[Sequence[int]] = None,
    modes: Sequence[str] = ("symbolic", "window", "combined"),
    tolerance: float = 0.2,
    timeline_epsilon: float = 0.01,
) -> Dict[str, Any]:
    """Scores recognisers on labelled demonstrations, as ``skillseg evaluate`` does.

    Returns a dict: ``files``; ``recognisers`` with, per mode, ``C`` (share of samples labelled
    correctly), ``C_time_weighted``, ``line_f1`` (lines within ``tolerance`` seconds),
    ``lines``, segment counts, ``edit_distance``, ``exact_sequences`` and ``per_skill`` recall
    and precision; ``timeline`` (the Douglas-Peucker time-line's line F1); ``uncertainty``;
    and ``per_file``. Without ``model``, the built-in default model.
    """
    text = _skillseg.evaluate_json(
        data,
        model,
        None if users is None else list(users),
        list(modes),
        tolerance,
        timeline_epsilon,
    )
    return json.loads(text)
