"""Type stubs of cosim's extension module (python/src/lib.rs)."""

from os import PathLike
from typing import Any, Callable, Optional, Union

_Path = Union[str, PathLike]
_Info = dict[str, Any]

class Env:
    def __init__(
        self,
        scenario: _Path,
        backend: str,
        overrides: list[str],
        program: _Path,
        prefetch: bool = True,
    ) -> None: ...
    def reset(self, seed: int, next: Optional[int] = None) -> tuple[bytearray, _Info]: ...
    def step(self, action: int) -> tuple[bytearray, float, bool, bool, _Info]: ...
    def render_rgb(self) -> tuple[int, int, bytearray]: ...
    def close(self) -> None: ...

class Vector:
    num_envs: int
    def __init__(
        self,
        scenario: _Path,
        backend: str,
        overrides: list[str],
        num_envs: int,
        program: _Path,
    ) -> None: ...
    def advance(
        self, work: list[Optional[tuple[str, int, Optional[int]]]]
    ) -> list[Optional[tuple[Any, ...]]]: ...
    def close(self) -> None: ...

def describe(
    scenario: _Path, overrides: list[str]
) -> tuple[str, int, list[tuple[float, float]], list[str]]: ...
def evaluate(
    decide: Callable[[bytearray], int],
    name: str,
    scenario: _Path,
    overrides: list[str],
    backend: str,
    trials: int,
    episodes: int,
    seed: int,
    out: _Path,
    program: _Path,
    sumo_drives: bool = False,
) -> str: ...
def run_worker(backend: str) -> None: ...
def backend_unavailable(backend: str) -> Optional[str]: ...
def sumo_version() -> str: ...
