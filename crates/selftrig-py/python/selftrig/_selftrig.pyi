# Type stubs of the native module (the Python half in this package gives the public API).
from typing import Any, Callable, Dict, List, Optional, Tuple

__version__: str

class SelftrigError(Exception): ...

class ScenarioError(SelftrigError, ValueError):
    file: str
    key: str
    line: Optional[int]
    column: Optional[int]
    message: str

def describe(text: str, file: str) -> Dict[str, Any]: ...
def run(
    text: str,
    file: str,
    threads: Optional[int] = None,
    trajectories: bool = False,
    dt: Optional[float] = None,
    progress: Optional[Callable[[int], Any]] = None,
) -> Dict[str, Any]: ...
def run_shard(text: str, file: str, index: int, count: int, threads: Optional[int] = None) -> str: ...
def merge_shards(texts: List[str], names: Optional[List[str]] = None) -> Dict[str, Any]: ...
def example(name: str) -> Optional[str]: ...
def examples() -> List[Tuple[str, str]]: ...
def robust_interval(r: bytes, nu: List[float]) -> bytes: ...
def lebesgue_interval(r: bytes, l: float, m1: float, m2: float, delta: float, wbar: float = 0.0) -> bytes: ...
def tuning_rule_values(r: bytes, nu: List[float], l: float, m1: float, m2: float = 0.0, wbar: float = 0.0) -> bytes: ...
def tuning_rule_max(nu: List[float], l: float, m1: float, m2: float = 0.0, wbar: float = 0.0, delta: float = ...) -> Tuple[float, float, float, bool]: ...
def _panic_for_test() -> None: ...
def design(
    text: str,
    file: str,
    radius: float,
    seed: int = 1,
    certificate: Optional[str] = None,
    d_max: bool = False,
    delay: Optional[float] = None,
    losses: Optional[int] = None,
) -> str: ...
def tune(
    text: str,
    file: str,
    delta: float,
    h_max: float,
    nu0: Optional[float] = None,
    l: Optional[float] = None,
    m1: Optional[float] = None,
    m2: Optional[float] = None,
    radius: Optional[float] = None,
    strategy: Optional[str] = None,
    certificate: Optional[str] = None,
    delay: Optional[float] = None,
    losses: int = 0,
) -> str: ...
def verify_doc(text: str, file: str, samples: int = 8, paths: int = 4, seed: int = 1, threads: Optional[int] = None) -> Tuple[str, bool]: ...
def check_text(text: str, file: str) -> str: ...
def reproduce(out: Optional[str] = None, threads: Optional[int] = None) -> Dict[str, Any]: ...
def certify(
    text: str,
    file: str,
    radius: float,
    strategy: Optional[str] = None,
    max_boxes: int = 200000,
    seed: int = 1,
    order: int = 4,
    threads: Optional[int] = None,
    delay: Optional[float] = None,
    losses: Optional[int] = None,
    files: Optional[Dict[str, str]] = None,
) -> Tuple[str, str, bool]: ...
def certify_timing(
    text: str,
    file: str,
    radius: float,
    rule: Optional[str] = None,
    strategy: Optional[str] = None,
    bisections: int = 9,
    cap: float = 1.0,
    order: int = 4,
    threads: Optional[int] = None,
    files: Optional[Dict[str, str]] = None,
) -> Tuple[str, str]: ...
def traffic(
    text: str,
    file: str,
    strategy: str,
    depth: int = 1,
    kind: Optional[str] = None,
    radius: Optional[float] = None,
    bisections: int = 4,
    cap: float = 1.0,
    files: Optional[Dict[str, str]] = None,
    format: str = "json",
) -> str: ...
