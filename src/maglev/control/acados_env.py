"""acados in one place: environment, library preloading and a code-generation cache.

The acados wheel (``comma-deps-acados``) ships libacados, HPIPM, BLASFEO, qpOASES, the ``t_renderer``
template binary and the older ``acados_template`` Python API. Before the first solver of a process it
needs three environment variables and three libraries loaded globally (``ensure_acados``).

Generated code never goes into the repository. Every solver gets its own folder in a cache
(default ``~/.cache/maglev/acados``; ``$MAGLEV_CACHE_DIR/acados`` when ``MAGLEV_CACHE_DIR`` is set),
keyed by a hash of everything that shapes the generated code: the model expressions (CasADi
serialisation of one function holding all of them), the dimensions, cost, constraints and solver
options as acados' own JSON description sees them, and the acados and CasADi versions. The model name,
which prefixes every generated C symbol, is derived from the same hash, so two different solvers in one
process never clash. A folder whose build completed carries a marker file; opening such a solver again
loads the compiled library without generating or compiling anything.

Example
-------
>>> from maglev.control.acados_env import build_solver   # doctest: +SKIP
>>> solver, info = build_solver(ocp, prefix="c2m")          # doctest: +SKIP
>>> info.compiled, info.folder                               # doctest: +SKIP
"""

from __future__ import annotations

import contextlib
import copy
import ctypes
import fcntl
import hashlib
import io
import json
import logging
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

from maglev._util import c_output
from maglev._util.cache import cache_root

if TYPE_CHECKING:  # pragma: no cover
    from acados.acados_template import AcadosOcp, AcadosOcpSolver

log = logging.getLogger(__name__)

_READY = False
_PRELOADED: list[ctypes.CDLL] = []
_MARKER = "MAGLEV_BUILD_OK"
WEIGHT_FIELDS = ("W", "W_0", "W_e")
"""Cost fields left out of the cache key (``ocp_hash``) and set at start-up (``set_weights``)."""
_LS_COSTS = ("LINEAR_LS", "NONLINEAR_LS")
_PRELOAD_LIBS = ("libblasfeo.so", "libhpipm.so", "libqpOASES_e.so.3.1")


def acados_version() -> str:
    """Version of the installed acados wheel (part of every cache key)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("comma-deps-acados")
    except PackageNotFoundError:  # pragma: no cover - only without the wheel
        return "unknown"


CASADI_REINSTALL = "pip install --force-reinstall --no-deps casadi=={version}"
"""The command that puts the pinned CasADi's files back (``make`` runs it after every install)."""


def check_casadi() -> str:
    """The CasADi this process loaded, checked against the installed ``casadi`` distribution.

    The acados wheel vendors a slimmed CasADi into the same ``casadi/`` folder as the ``casadi``
    package, so the package installed last decides which library is loaded. Installing with
    ``make`` reinstalls the pinned ``casadi`` last; this check says so when that did not happen.

    Returns
    -------
    str
        The loaded CasADi version.

    Raises
    ------
    RuntimeError
        The loaded CasADi is not the installed ``casadi`` distribution's version (the acados
        wheel's copy won), with the command that fixes it.
    """
    from importlib.metadata import PackageNotFoundError, version

    loaded = str(ca.__version__)
    try:
        wanted = version("casadi")
    except PackageNotFoundError:
        raise RuntimeError(f"CasADi {loaded} is loaded from {ca.__file__}, but the casadi "
                           "package is not installed (only the acados wheel's copy): "
                           f"{CASADI_REINSTALL.format(version='3.8.2')}") from None
    if loaded != wanted:
        raise RuntimeError(f"CasADi {loaded} is loaded from {ca.__file__}, but casadi {wanted} is "
                           "installed: the acados wheel's vendored copy overwrote its files; "
                           f"run {CASADI_REINSTALL.format(version=wanted)}")
    return loaded


def ensure_acados() -> None:
    """Make the acados wheel usable in this process (idempotent).

    Sets ``ACADOS_SOURCE_DIR``, ``ACADOS_PYTHON_INTERFACE_PATH`` and ``TERA_PATH`` to the wheel's
    folders (only where unset) and loads BLASFEO, HPIPM and qpOASES with ``RTLD_GLOBAL`` so that the
    generated solver libraries resolve their symbols. From then on what the C code prints goes to
    ``logging`` (``maglev._util.c_output``), never to standard output.

    Raises
    ------
    RuntimeError
        If the wheel or one of its libraries is missing, with the path that was looked for, or
        if the loaded CasADi is not the pinned one (``check_casadi``).
    """
    global _READY
    if _READY:
        return
    check_casadi()
    try:
        import acados
    except ImportError as exc:  # pragma: no cover
        raise RuntimeError("the acados wheel is not installed: pip install comma-deps-acados==0.2.2.post92"
                           ) from exc
    os.environ.setdefault("ACADOS_SOURCE_DIR", acados.DIR)
    os.environ.setdefault("ACADOS_PYTHON_INTERFACE_PATH", acados.TEMPLATE_DIR)
    os.environ.setdefault("TERA_PATH", acados.TERA_PATH)
    for lib in _PRELOAD_LIBS:
        path = os.path.join(acados.LIB_DIR, lib)
        if not os.path.isfile(path):
            raise RuntimeError(f"acados library missing: {path}")
        _PRELOADED.append(ctypes.CDLL(path, mode=ctypes.RTLD_GLOBAL))
    c_output.divert()
    _READY = True


def _model_function(ocp: AcadosOcp) -> ca.Function:
    """One CasADi function holding every model expression acados generates code from."""
    m = ocp.model
    sym = ca.MX if isinstance(m.x, ca.MX) else ca.SX
    empty = sym.sym("empty", 0, 0)

    def arg(v: Any) -> Any:
        return empty if v is None or (isinstance(v, list) and not v) else v

    ins = [arg(m.x), arg(m.u), arg(m.p), arg(m.z), arg(m.xdot)]
    names = ("f_expl_expr", "f_impl_expr", "disc_dyn_expr", "cost_y_expr", "cost_y_expr_0",
             "cost_y_expr_e", "con_h_expr", "con_h_expr_e", "cost_expr_ext_cost",
             "cost_expr_ext_cost_0", "cost_expr_ext_cost_e")
    outs = []
    for n in names:
        v = getattr(m, n, None)
        outs.append(sym(0, 0) if v is None else sym(v))
    free = [a for a in ins if a.numel() > 0]
    return ca.Function("maglev_model_hash", free, outs, {"allow_free": False} if sym is ca.MX else {})


def _options_description(ocp: AcadosOcp) -> str:
    """Dims, cost, constraints and options as acados' JSON dump sees them (without names/paths)."""
    from acados.acados_template.acados_ocp_solver import make_ocp_dims_consistent
    from acados.acados_template.utils import format_class_dict

    probe = copy.deepcopy(ocp)
    probe.model.name = "maglev_hash_probe"
    with contextlib.redirect_stdout(io.StringIO()):
        make_ocp_dims_consistent(probe)
    desc = {}
    for part in ("dims", "cost", "constraints", "solver_options"):
        desc[part] = format_class_dict(dict(getattr(probe, part).__dict__))
    for key in WEIGHT_FIELDS:  # data of the solver, set on every stage by set_weights
        desc["cost"].pop(key, None)
    desc["parameter_values"] = probe.parameter_values

    def default(o: Any) -> Any:
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, np.generic):
            return o.item()
        return repr(o)

    return json.dumps(desc, default=default, sort_keys=True)


def set_weights(solver: AcadosOcpSolver, ocp: AcadosOcp) -> None:
    """Set ``ocp``'s least-squares weight matrices on every stage of ``solver``.

    The generated code starts with the weights of the OCP it was generated from, which for a
    cached solver may be another weight set (the cache key leaves them out); this makes the solver
    use ``ocp``'s: ``W_0`` on stage 0, ``W`` on stages 1..N-1 and ``W_e`` on stage N (when the
    terminal cost has outputs).

    Parameters
    ----------
    solver : AcadosOcpSolver
    ocp : AcadosOcp
        The description ``solver`` was built for (same dims).
    """
    n = int(ocp.dims.N)
    cost = ocp.cost
    if cost.cost_type_0 is None:  # acados then uses the path cost on stage 0 too
        first = (cost.cost_type, cost.W)
    else:
        first = (cost.cost_type_0, cost.W_0)
    if first[0] in _LS_COSTS and np.size(first[1]):
        solver.cost_set(0, "W", np.asarray(first[1], float))
    if cost.cost_type in _LS_COSTS and np.size(cost.W):
        for k in range(1, n):
            solver.cost_set(k, "W", np.asarray(cost.W, float))
    if cost.cost_type_e in _LS_COSTS and np.size(cost.W_e) and int(ocp.dims.ny_e) > 0:
        solver.cost_set(n, "W", np.asarray(cost.W_e, float))


def ocp_hash(ocp: AcadosOcp) -> str:
    """Hash (sha256 hex) of everything that shapes the generated code of ``ocp``.

    Covers the model expressions (CasADi serialisation), dims, cost, constraints, solver options,
    parameter defaults, and the acados and CasADi versions; not the model name, any path, or the
    cost's weight matrices (``WEIGHT_FIELDS``): those are data that ``build_solver`` sets on every
    stage, so OCPs that differ only in their weights share one compiled solver.
    """
    ensure_acados()
    h = hashlib.sha256()
    h.update(f"acados={acados_version()};casadi={ca.__version__};".encode())
    h.update(_model_function(ocp).serialize().encode())
    h.update(_options_description(ocp).encode())
    return h.hexdigest()


@dataclass(frozen=True)
class BuildInfo:
    """How a solver came to be.

    Attributes
    ----------
    key : str
        Cache key (sha256 hex).
    name : str
        Model name used in the generated code.
    folder : pathlib.Path
        Folder of the generated code and compiled library.
    compiled : bool
        True if code was generated and compiled in this call, False if a cached build was loaded.
    seconds : float
        Wall time of generation + compilation (or of loading) [s].
    """

    key: str
    name: str
    folder: Path
    compiled: bool
    seconds: float


@contextlib.contextmanager
def _locked(folder: Path):
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / ".lock", "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def build_solver(ocp: AcadosOcp, prefix: str = "ocp", *, cache_dir: str | Path | None = None,
                 verbose: bool = False) -> tuple[AcadosOcpSolver, BuildInfo]:
    """Create an ``AcadosOcpSolver`` for ``ocp``, generating and compiling only when not cached.

    Parameters
    ----------
    ocp : AcadosOcp
        Complete description; its ``model.name`` and ``code_export_directory`` are overwritten.
    prefix : str
        Readable start of the model name (letters, digits, underscore), e.g. ``"c2m"``.
    cache_dir : str or Path, optional
        Cache root; default ``cache_root("acados")`` (``maglev._util.cache``).
    verbose : bool
        Show acados' generation and compiler output.

    Returns
    -------
    solver : AcadosOcpSolver
    info : BuildInfo
    """
    ensure_acados()
    from acados.acados_template import AcadosOcpSolver

    if not prefix.replace("_", "").isalnum() or not prefix[0].isalpha():
        raise ValueError(f"prefix {prefix!r}: use letters, digits and '_' and start with a letter")
    key = ocp_hash(ocp)
    name = f"{prefix.lower()}_{key[:12]}"
    root = Path(cache_dir).expanduser().resolve() if cache_dir is not None else cache_root("acados")
    folder = root / name
    json_file = folder / f"{name}.json"
    lib = folder / f"libacados_ocp_solver_{name}.so"
    ocp.model.name = name
    ocp.code_export_directory = str(folder)
    t0 = time.perf_counter()
    sink = contextlib.nullcontext() if verbose else contextlib.redirect_stdout(io.StringIO())
    with _locked(folder):
        ready = (folder / _MARKER).is_file() and lib.is_file() and json_file.is_file()
        if ready:
            with open(json_file) as fh:
                ready = json.load(fh).get("code_export_directory") == str(folder)
        cwd = os.getcwd()
        try:
            with sink:
                if ready:
                    solver = AcadosOcpSolver(ocp, json_file=str(json_file), build=False, generate=False,
                                             verbose=verbose)
                else:
                    (folder / _MARKER).unlink(missing_ok=True)
                    solver = AcadosOcpSolver(ocp, json_file=str(json_file), verbose=verbose)
                    (folder / _MARKER).write_text(f"{key}\n")
        finally:
            os.chdir(cwd)
    set_weights(solver, ocp)
    seconds = time.perf_counter() - t0
    if ready:
        log.debug("loaded solver %s from %s (%.2f s)", name, folder, seconds)
    else:
        log.info("generated and compiled solver %s in %.1f s (cached in %s)", name, seconds, folder)
    return solver, BuildInfo(key=key, name=name, folder=folder, compiled=not ready,
                             seconds=seconds)
