"""numba's on-disk cache, keyed on the sources each compiled function is built from.

numba keys a cached function by its own file's modification time and size only, so a
function compiled with an inlined callee (or a global constant) from another module
would keep running the old code after an edit there. Keying every function on a hash of
the whole package fixed that, but then any edit (a road, a report) recompiled every
kernel, about 27 s. Here each function is keyed on the sources of the project modules
its compiled code could use (:func:`closure`: its module, and transitively every module
from which it imports a compiled function, a constant, an enumeration or a module, read
from the ``import`` statements): an edit recompiles the functions that could have seen
it, and an edit of a road, a controller or a report recompiles none.

A kernel instantiated from templates (:func:`suspension.numerics.kernel_template.instantiate`)
names the modules of its bound functions and a digest of its bound constants in its
globals (``__kernel_key__``); they join its key.

The cache lives under ``~/.cache/suspension-testbed/numba`` (``XDG_CACHE_HOME`` honoured;
``NUMBA_CACHE_DIR`` set by the user replaces this scheme by numba's own). Its files are
sealed with a digest and checked where read; a damaged one is rebuilt, an unwritable or
full cache never stops a run, and nothing is ever written into the package's tree
(:func:`_seal_numba_cache`, :mod:`suspension._artefacts`).
"""

from __future__ import annotations

import ast
import enum
import functools
import hashlib
import importlib
import os
from pathlib import Path

import numpy as np

#: The folder holding the project's packages.
ROOT = Path(__file__).resolve().parent.parent
#: The project's packages whose modules are followed.
PACKAGES = ("suspension", "envs", "controllers", "benchmarks")
#: The global through which an instantiated kernel names its dependencies.
KEY_GLOBAL = "__kernel_key__"


def cache_root() -> Path:
    """``$XDG_CACHE_HOME/suspension-testbed`` (default ``~/.cache/suspension-testbed``)."""
    base = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache"))
    return base / "suspension-testbed"


def module_file(name: str) -> Path | None:
    """The source file of project module ``name`` (a package's ``__init__.py``), or None."""
    if name.split(".")[0] not in PACKAGES:
        return None
    base = ROOT.joinpath(*name.split("."))
    for p in (base.with_suffix(".py"), base / "__init__.py"):
        if p.is_file():
            return p
    return None


def _top_level_imports(path: Path, name: str) -> list[tuple[str, tuple[str, ...]]]:
    """``(module, names)`` of each import statement outside functions and classes in
    ``path`` (module ``name``); ``names`` empty for ``import module``."""
    is_pkg = path.name == "__init__.py"
    package = name if is_pkg else name.rpartition(".")[0]
    out = []

    def visit(body) -> None:
        for node in body:
            if isinstance(node, ast.Import):
                out.extend((a.name, ()) for a in node.names)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    parts = package.split(".")
                    up = parts[: len(parts) - node.level + 1]
                    base = ".".join(up + ([node.module] if node.module else []))
                else:
                    base = node.module or ""
                out.append((base, tuple(a.name for a in node.names)))
            elif isinstance(node, (ast.If, ast.Try)):
                for part in ("body", "orelse", "finalbody", "handlers"):
                    for sub in getattr(node, part, []):
                        visit(sub.body if isinstance(sub, ast.ExceptHandler) else [sub])

    visit(ast.parse(path.read_bytes(), str(path)).body)
    return out


def _compiled_in(value) -> bool:
    """Whether numba could compile ``value`` into a kernel: a compiled function, a number,
    an array, an enumeration, a string or a tuple of those (not a class or a Python function)."""
    if hasattr(value, "py_func"):  # a numba dispatcher
        return True
    constants = (bool, int, float, complex, str, bytes, np.ndarray, np.generic, enum.Enum)
    if isinstance(value, constants):
        return True
    if isinstance(value, type) and issubclass(value, enum.Enum):
        return True
    return isinstance(value, tuple) and any(_compiled_in(v) for v in value)


@functools.cache
def direct_imports(name: str, compiled_only: bool = True) -> frozenset[str]:
    """The project modules whose contents compiled code in module ``name`` could use.

    ``import m`` counts (a module object); ``from m import a, b`` counts if ``a`` or ``b``
    is a submodule or something numba compiles in (:func:`_compiled_in`: a compiled
    function, a constant, an enumeration). ``from suspension.road import Road`` (a class)
    does not: a road is sampled in Python, not in a kernel. A name that cannot be looked
    up counts (the safe side). With ``compiled_only`` False every project module imported
    at the top level counts (what Python code in ``name`` could run).
    """
    path = module_file(name)
    if path is None:
        return frozenset()
    out = set()
    for mod, names in _top_level_imports(path, name):
        if module_file(mod) is None:
            continue
        if not names or not compiled_only:
            out.add(mod)
            continue
        try:
            src = importlib.import_module(mod)
        except Exception:  # a module that cannot be imported: count it
            out.add(mod)
            continue
        for n in names:
            if n == "*":
                out.add(mod)
            elif module_file(f"{mod}.{n}") is not None:  # a submodule
                out.add(f"{mod}.{n}")
            elif not hasattr(src, n) or _compiled_in(getattr(src, n)):
                out.add(mod)
    out.discard(name)
    return frozenset(out)


@functools.cache
def closure(name: str, compiled_only: bool = True) -> frozenset[str]:
    """Module ``name`` and every project module its compiled code (or, ``compiled_only``
    False, its Python code) could use, transitively (:func:`direct_imports`)."""
    seen, todo = {name}, [name]
    while todo:
        for dep in direct_imports(todo.pop(), compiled_only):
            if dep not in seen:
                seen.add(dep)
                todo.append(dep)
    return frozenset(m for m in seen if module_file(m) is not None)


@functools.cache
def _file_digest(path: Path) -> bytes:
    return hashlib.sha1(path.read_bytes()).digest()


def sources_digest(modules, compiled_only: bool = True) -> str:
    """A hash of the sources of ``modules`` and what they use (:func:`closure`)."""
    mods = sorted(set().union(*(closure(m, compiled_only) for m in modules))) if modules else []
    h = hashlib.sha1()
    for m in mods:
        h.update(m.encode() + b"\0" + _file_digest(module_file(m)))
    return h.hexdigest()[:16]


def kernel_key(py_func) -> str:
    """The cache key of a compiled function: its sources' digest (module docstring)."""
    g = py_func.__globals__
    modules, data = g.get(KEY_GLOBAL, ((py_func.__module__,), ""))
    mods = set(modules) | {py_func.__module__}
    if data:
        return f"{sources_digest(mods)}-{data[:8]}"
    return sources_digest(mods)


def install() -> None:
    """Put the closure-keyed locator first in numba's list (unless ``NUMBA_CACHE_DIR`` is set)."""
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    from numba.core import caching

    class ClosureKeyedLocator(caching._CacheLocator):
        """A project function's cache folder and stamp, from its sources' digest."""

        def __init__(self, py_func, py_file):
            self._py_file = py_file
            self._lineno = py_func.__code__.co_firstlineno
            self._key = kernel_key(py_func)
            rel = Path(py_file).resolve().relative_to(ROOT).with_suffix("")
            self._cache_path = str(cache_root() / "numba" / self._key / rel)

        def get_cache_path(self):
            return self._cache_path

        def get_source_stamp(self):
            return self._key

        def get_disambiguator(self):
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func, py_file):
            try:
                Path(py_file).resolve().relative_to(ROOT)
            except ValueError:
                return None
            if module_file(getattr(py_func, "__module__", "") or "") is None:
                return None
            self = cls(py_func, py_file)
            try:
                self.ensure_cache_path()
            except OSError as e:
                if not os.access(self._cache_path, os.R_OK | os.X_OK):
                    # a cache that cannot even be made: this run's kernels in a folder of
                    # its own, never in the package's tree
                    self._cache_path = str(_run_folder() / self._key / Path(self._cache_path).name)
                    os.makedirs(self._cache_path, exist_ok=True)
                _art().note(
                    f"the kernel cache under {cache_root()} cannot be written "
                    f"({e.strerror or e}): what is not there is compiled every run"
                )
            return self

    impl = getattr(caching, "CacheImpl", None) or caching._CacheImpl  # renamed in numba 0.60s
    classes = impl._locator_classes
    if not any(c.__name__ == "ClosureKeyedLocator" for c in classes):
        classes.insert(0, ClosureKeyedLocator)
        _seal_numba_cache(caching)


def _art():
    from suspension import _artefacts

    return _artefacts


@functools.cache
def _run_folder() -> Path:
    import tempfile

    return Path(tempfile.mkdtemp(prefix="suspension-testbed-kernels-"))


def _seal_numba_cache(caching) -> None:
    """numba's index and data files of the project's functions sealed with a digest and
    checked where read (:mod:`suspension._artefacts`); a damaged entry is removed and its
    function recompiled, saying so in one line; an unwritable or full cache is said once
    and the run goes on (the kernel compiled, not saved)."""
    import io
    import pickle

    art = _art()
    f_cls, c_cls = caching.IndexDataCacheFile, caching.Cache
    orig = {n: getattr(f_cls, n) for n in ("_save_index", "_load_index", "_save_data",
                                          "_load_data")}  # fmt: skip
    load_overload, save_overload = c_cls.load_overload, c_cls.save_overload

    def ours(path) -> bool:
        p = str(path)
        return p.startswith(str(cache_root())) or p.startswith(str(_run_folder()))

    def _save_data(self, name, data):
        if not ours(self._cache_path):
            return orig["_save_data"](self, name, data)
        with self._open_for_write(self._data_path(name)) as f:
            f.write(art.seal(self._dump(data)))

    def _load_data(self, name):
        if not ours(self._cache_path):
            return orig["_load_data"](self, name)
        path = self._data_path(name)
        with open(path, "rb") as f:
            return pickle.loads(art.unseal(f.read(), path))

    def _save_index(self, overloads):
        if not ours(self._cache_path):
            return orig["_save_index"](self, overloads)
        head = pickle.dumps(self._version, protocol=-1)
        with self._open_for_write(self._index_path) as f:
            f.write(art.seal(head + self._dump((self._source_stamp, overloads))))

    def _load_index(self):
        if not ours(self._cache_path):
            return orig["_load_index"](self)
        try:
            with open(self._index_path, "rb") as f:
                raw = f.read()
        except FileNotFoundError:
            return {}
        stream = io.BytesIO(art.unseal(raw, self._index_path))
        if pickle.load(stream) != self._version:
            return {}
        stamp, overloads = pickle.loads(stream.read())
        return overloads if stamp == self._source_stamp else {}

    def _drop(self) -> None:
        folder = Path(self._cache_path)
        index = Path(self._cache_file._index_path)
        for p in [index, *folder.glob(index.name.replace(".nbi", ".*.nbc"))]:
            try:
                p.unlink(missing_ok=True)
            except OSError:
                pass

    def _load_overload(self, sig, target_context):
        try:
            return load_overload(self, sig, target_context)
        except Exception as e:  # damaged in any way: garbage, truncated, a flipped byte
            if not ours(self._cache_path):
                raise
            _drop(self)
            name = getattr(self._py_func, "__qualname__", self._name)
            art.note(f"the cached kernel {name} was damaged ({type(e).__name__}); "
                     f"recompiling it into {self._cache_path}")  # fmt: skip
            return None

    def _save_overload(self, sig, data):
        try:
            return save_overload(self, sig, data)
        except Exception as e:  # read-only, full, or a damaged index in the way
            if not ours(self._cache_path):
                raise
            art.note(f"cannot save compiled kernels under {cache_root()} ({type(e).__name__}: "
                     f"{e}): they are compiled again next run")  # fmt: skip

    for name, fn in (("_save_data", _save_data), ("_load_data", _load_data),
                     ("_save_index", _save_index), ("_load_index", _load_index)):  # fmt: skip
        setattr(f_cls, name, fn)
    c_cls.load_overload, c_cls.save_overload = _load_overload, _save_overload
