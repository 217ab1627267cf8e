# Type stubs of the native module (the Python half in this package gives the public API);
# checked against the built module by `python -m mypy.stubtest selftrig._selftrig`.
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple

__all__ = [
    "HAS_SOS",
    "ScenarioError",
    "SelftrigError",
    "__version__",
    "_panic_for_test",
    "certify",
    "certify_timing",
    "check_text",
    "codegen",
    "describe",
    "design",
    "design_global",
    "example",
    "examples",
    "lebesgue_interval",
    "lyapunov",
    "merge_shards",
    "reproduce",
    "robust_interval",
    "run",
    "run_figures",
    "run_shard",
    "traffic",
    "tune",
    "tune_global",
    "tuning_rule_max",
    "tuning_rule_values",
    "verify_doc",
]
__version__: str
HAS_SOS: bool

class SelftrigError(Exception): ...

class ScenarioError(SelftrigError, ValueError):
    file: str
    key: str
    line: Optional[int]
    column: Optional[int]
    message: str

def describe(text: str, file: str, files: Optional[Dict[str, str]] = None) -> Dict[str, Any]: ...
def run(
    text: str,
    file: str,
    threads: Optional[int] = None,
    trajectories: bool = False,
    dt: Optional[float] = None,
    progress: Optional[Callable[[int], Any]] = None,
    files: Optional[Dict[str, str]] = None,
) -> Dict[str, Any]: ...
def run_shard(text: str, file: str, index: int, count: int, threads: Optional[int] = None, files: Optional[Dict[str, str]] = None) -> str: ...
def merge_shards(texts: Sequence[str], names: Optional[Sequence[str]] = None) -> Dict[str, Any]: ...
def example(name: str) -> Optional[str]: ...
def examples() -> List[Tuple[str, str]]: ...
def robust_interval(r: bytes, nu: Sequence[float]) -> bytes: ...
def lebesgue_interval(r: bytes, l: float, m1: float, m2: float, delta: float, wbar: float = 0.0) -> bytes: ...
def tuning_rule_values(r: bytes, nu: Sequence[float], l: float, m1: float, m2: float = 0.0, wbar: float = 0.0) -> bytes: ...
def tuning_rule_max(nu: Sequence[float], l: float, m1: float, m2: float = 0.0, wbar: float = 0.0, delta: float = ...) -> Tuple[float, float, float, bool]: ...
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
def design_global(
    text: str,
    file: str,
    radii: Optional[Sequence[float]] = None,
    radius_max: Optional[float] = None,
    radius_min: Optional[float] = None,
    grid: int = 8,
    delta: Optional[float] = None,
    max_boxes: int = 200000,
    tol: float = 0.05,
    seed: int = 1,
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
    losses: Optional[int] = None,
) -> str: ...
def tune_global(
    text: str,
    file: str,
    delta: float,
    h_max: float,
    nu0: Optional[float] = None,
    strategy: Optional[str] = None,
    radii: Optional[Sequence[float]] = None,
    radius_max: Optional[float] = None,
    radius_min: Optional[float] = None,
    grid: int = 8,
    max_boxes: int = 200000,
    tol: float = 0.05,
) -> Tuple[str, str]: ...
def codegen(
    text: str,
    file: str,
    strategy: str,
    lang: str,
    prefix: str,
    precision: str,
    certificate: Optional[Tuple[str, str]] = None,
    out: Optional[str] = None,
) -> Tuple[List[Tuple[str, str]], str]: ...
def verify_doc(text: str, file: str, samples: int = 8, paths: int = 4, seed: int = 1, threads: Optional[int] = None) -> Tuple[str, bool]: ...
def check_text(text: str, file: str) -> str: ...
def reproduce(out: Optional[str] = None, threads: Optional[int] = None) -> Dict[str, Any]: ...
def certify(
    text: str,
    file: str,
    radius: Optional[float] = None,
    strategy: Optional[str] = None,
    max_boxes: int = 200000,
    seed: int = 1,
    order: int = 4,
    threads: Optional[int] = None,
    delay: Optional[float] = None,
    losses: Optional[int] = None,
    files: Optional[Dict[str, str]] = None,
    lower: Optional[List[float]] = None,
    upper: Optional[List[float]] = None,
) -> Tuple[str, str, bool]: ...
def certify_timing(
    text: str,
    file: str,
    radius: Optional[float] = None,
    rule: Optional[str] = None,
    strategy: Optional[str] = None,
    bisections: Optional[int] = None,
    cap: float = 1.0,
    order: int = 4,
    threads: Optional[int] = None,
    files: Optional[Dict[str, str]] = None,
    lower: Optional[List[float]] = None,
    upper: Optional[List[float]] = None,
    grid: Optional[List[int]] = None,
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
def run_figures(
    text: str,
    file: str,
    summary_csv: str,
    runs: int = 3,
    dt: Optional[float] = None,
    threads: Optional[int] = None,
    files: Optional[Dict[str, str]] = None,
) -> str: ...
def lyapunov(text: str, file: str, radius: float, degree: int = 4) -> Tuple[str, str, bool]: ...
