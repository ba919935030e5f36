"""numba's cache is keyed on the sources a compiled function can use, not on the whole package.

An edit of a module that compiled code imports from (a compiled function, a constant, an
enumeration) changes the function's key, so it is recompiled; an edit of a road, a
controller or a report changes no kernel's key (``suspension._kernel_cache``).
"""

import textwrap

import numpy as np

from suspension import _kernel_cache as kc
from suspension import fluid


def _package(tmp_path, monkeypatch, files: dict[str, str]):
    pkg = tmp_path / "kcpkg"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    for name, text in files.items():
        (pkg / f"{name}.py").write_text(textwrap.dedent(text))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(kc, "ROOT", tmp_path)
    monkeypatch.setattr(kc, "PACKAGES", ("kcpkg",))
    for f in (kc.direct_imports, kc.closure, kc._file_digest):
        f.cache_clear()
    return pkg


def test_only_imports_that_compiled_code_can_use_are_followed(tmp_path, monkeypatch):
    pkg = _package(tmp_path, monkeypatch, {
        "consts": "N_SLOTS = 7\n",
        "shapes": "class Road:\n    pass\n",
        "helpers": "import numpy as np\nTABLE = np.arange(3.0)\n",
        "kernel": """
            from kcpkg.consts import N_SLOTS
            from kcpkg.shapes import Road
            from kcpkg import helpers
            """,
    })  # fmt: skip
    try:
        assert kc.closure("kcpkg.kernel") == {"kcpkg.kernel", "kcpkg.consts", "kcpkg.helpers"}
        key = kc.sources_digest(["kcpkg.kernel"])
        (pkg / "shapes.py").write_text("class Road:\n    '''edited'''\n")
        kc._file_digest.cache_clear()
        assert kc.sources_digest(["kcpkg.kernel"]) == key  # a class: Python's, not numba's
        (pkg / "consts.py").write_text("N_SLOTS = 8\n")
        kc._file_digest.cache_clear()
        assert kc.sources_digest(["kcpkg.kernel"]) != key  # a constant numba freezes in
        # the Python code's closure (plans, identifications) follows every import
        assert "kcpkg.shapes" in kc.closure("kcpkg.kernel", compiled_only=False)
    finally:
        for f in (kc.direct_imports, kc.closure, kc._file_digest):
            f.cache_clear()


def test_the_valve_kernels_do_not_depend_on_roads_controllers_or_reports():
    for kernel_module in ("suspension.vehicle.integrator", "suspension.actuators.full_valve",
                          "suspension.reduced.plant", "envs.core"):  # fmt: skip
        deps = kc.closure(kernel_module)
        assert "suspension.road" not in deps, kernel_module
        assert not [d for d in deps if d.split(".")[0] in ("controllers", "benchmarks")]
    deps = kc.closure("suspension.vehicle.integrator")
    assert {"suspension.valve.model", "suspension.vehicle.plant", "suspension._layout"} <= deps


def test_a_project_function_is_cached_under_its_own_key():
    path = fluid.orifice_flow._cache._cache_path
    assert kc.sources_digest(["suspension.fluid"]) in path
    assert str(kc.cache_root()) in path
    assert np.isfinite(fluid.orifice_flow(0.7, 1e-6, 1e5, 870.0, 1e4))
