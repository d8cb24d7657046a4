"""Type stubs of the compiled part of skillseg; import ``skillseg`` instead."""

import os
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, "os.PathLike[str]"]
_Vector = Union[Sequence[float], npt.NDArray[np.float64]]

class SkillsegError(ValueError):
    """Invalid input or a failed operation, with the message the CLI prints."""

class Demonstration:
    """A kinesthetic demonstration: samples in strictly increasing time, labelled or not."""

    @staticmethod
    def from_arrays(
        time: npt.ArrayLike,
        position: npt.ArrayLike,
        orientation: npt.ArrayLike,
        force: npt.ArrayLike,
        torque: npt.ArrayLike,
        gripper_width: npt.ArrayLike,
        gripper_state: npt.ArrayLike,
        labels: Optional[Sequence[Optional[str]]] = None,
        source: str = "arrays",
    ) -> "Demonstration":
        """From arrays of shapes (n,), (n, 3), (n, 4), (n, 3), (n, 3), (n,), (n,);
        float64 arrays are read in place."""
    @staticmethod
    def from_dataframe(frame: Any, source: str = "DataFrame") -> "Demonstration":
        """From a pandas DataFrame with the CSV v1 columns."""
    def to_arrays(self) -> Dict[str, Any]:
        """``time``, ``position``, ``orientation``, ``force``, ``torque``, ``gripper_width``,
        ``gripper_state`` as NumPy arrays and ``labels`` (list of str or None)."""
    def to_dataframe(self) -> Any:
        """A pandas DataFrame with the CSV v1 columns."""
    def samples(
        self,
    ) -> List[Tuple[float, List[float], List[float], List[float], List[float], float, int]]:
        """The samples as the arguments of ``OnlineRecognizer.push``."""
    def write(self, path: _Path) -> None:
        """Writes CSV v1 (gzip for ``.gz``), atomically."""
    @property
    def labels(self) -> Optional[List[str]]: ...
    @property
    def source(self) -> str: ...
    @property
    def duration(self) -> float: ...
    def __len__(self) -> int: ...

def read(path: _Path, topics: Optional[str] = None) -> Demonstration:
    """Reads a CSV v1 file or a rosbag2 bag (``topics``: preset or TOML topic map)."""

class Segment:
    """One recognised skill."""

    @property
    def label(self) -> str: ...
    @property
    def start(self) -> float: ...
    @property
    def end(self) -> float: ...
    @property
    def start_index(self) -> int: ...
    @property
    def end_index(self) -> int: ...
    @property
    def stage(self) -> str: ...
    @property
    def scores(self) -> List[Tuple[str, float]]: ...
    @property
    def novelty(self) -> Optional[float]: ...
    @property
    def uncertain(self) -> bool: ...
    @property
    def parameters(self) -> Dict[str, Any]: ...
    def to_dict(self) -> Dict[str, Any]: ...

class TaskProgram:
    """The recognised task (TASK_FORMAT.md)."""

    @staticmethod
    def from_json(text: str) -> "TaskProgram": ...
    @property
    def segments(self) -> List[Segment]: ...
    @property
    def sequence(self) -> List[str]: ...
    def to_json(self) -> str:
        """The JSON ``skillseg segment --json`` prints."""
    def to_dict(self) -> Dict[str, Any]: ...
    def to_dataframe(self) -> Any:
        """A pandas DataFrame, one row per segment."""
    def __len__(self) -> int: ...

class Event:
    """What a pushed sample changed; one of the nested classes."""

    class Rejected(Event):
        index: int
        reason: str
    class Predicting(Event):
        start_index: int
        start_time: float
        label: str
    class GripperMoving(Event):
        start_index: int
        start_time: float
    class Preliminary(Event):
        label: str
        start_index: int
        end_index: int
        start: float
        end: float
    class Dropout(Event):
        index: int
        gap_s: float
        period_s: float
    class Finalized(Event):
        segments: List[Segment]

class OnlineRecognizer:
    """The online recogniser: push samples as they arrive."""

    def push(
        self,
        time: float,
        position: _Vector,
        orientation: _Vector,
        force: _Vector,
        torque: _Vector,
        gripper_width: float,
        gripper_state: int,
    ) -> List[Event]: ...
    def finish(self) -> List[Event]: ...
    def task(self) -> TaskProgram: ...
    @property
    def finalized(self) -> List[Segment]: ...
    def take_finalized(self) -> List[Segment]: ...
    @property
    def accepted(self) -> int: ...
    @property
    def buffered(self) -> int: ...
    def reset(self) -> None: ...

class Model:
    """A trained recogniser and its model file."""

    @staticmethod
    def default(retrain: bool = False) -> "Model":
        """The built-in default model, cached as the CLI caches it."""
    @staticmethod
    def load(path: _Path) -> "Model": ...
    def save(self, path: _Path) -> None: ...
    def recognize(self, demonstration: Union[Demonstration, Any, _Path], mode: str = "combined") -> TaskProgram:
        """``mode``: ``combined``, ``symbolic`` or ``window``."""
    def online(self) -> OnlineRecognizer: ...
    def with_search(self, search: str) -> "Model": ...
    @property
    def trained_on(self) -> str: ...
    @property
    def params(self) -> Dict[str, Any]: ...

def train_model(
    data: Any,
    users: Optional[List[int]] = None,
    search: str = "exact",
    features: Optional[str] = None,
    settings: Optional[str] = None,
) -> Model: ...
def simulate_json(
    out_dir: _Path, users: int, kinds: str, families: str, rate: str, seed: int, gzip: bool
) -> str: ...
def evaluate_json(
    data: Any,
    model: Optional[Model],
    users: Optional[List[int]],
    modes: List[str],
    tolerance: float,
    timeline_epsilon: float,
) -> str: ...
