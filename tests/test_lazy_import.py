"""Start-up: importing fusionodom leaves the heavy dependencies unloaded (issue 14)."""

import json
import subprocess
import sys

import pytest

from fusionodom.errors import MissingDependencyError, RegistryError
from fusionodom.registry import Registry

HEAVY = ("torch", "gtsam", "filterpy", "gymnasium", "timm", "cv2", "matplotlib")


def _loaded_after(code: str) -> list[str]:
    """Heavy modules in sys.modules after running ``code`` in a fresh interpreter."""
    probe = (
        f"{code}\nimport json, sys\nprint(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"
    )
    out = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True
    ).stdout
    return json.loads(out.strip().splitlines()[-1])


def test_import_fusionodom_loads_no_heavy_dependency():
    assert _loaded_after("import fusionodom; fusionodom.list_estimators()") == []


def test_names_are_listed_without_importing_their_modules():
    code = (
        "import fusionodom\n"
        "assert 'correlative' in fusionodom.list_estimators(), fusionodom.list_estimators()\n"
        "assert 'pose-graph' in fusionodom.list_fusers(), fusionodom.list_fusers()\n"
    )
    assert _loaded_after(code) == []


def test_cli_help_loads_no_heavy_dependency():
    code = (
        "import contextlib, io\n"
        "from fusionodom.cli.main import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    main([])\n"
    )
    assert _loaded_after(code) == []


@pytest.mark.parametrize("which", ["sim", "boreas"])
def test_cli_info_loads_neither_torch_nor_scipy(which, sim_log, boreas_log_dir):
    # Both logs declare a parity, so info runs the zig-zag check (NumPy, not torch): the
    # simulated one must show the simulated even_up; the Boreas scan's byte 10 says odd_up.
    log, key, want = (
        (sim_log, "detected", "even_up")
        if which == "sim"
        else (boreas_log_dir, "declared", "odd_up")
    )
    code = (
        "import contextlib, io, json, sys\n"
        "from fusionodom.cli.main import main\n"
        "out = io.StringIO()\n"
        "with contextlib.redirect_stdout(out):\n"
        f"    assert main(['info', {str(log)!r}, '--json']) == 0\n"
        "check = json.loads(out.getvalue())['chirp_check']\n"
        f"assert check[{key!r}] == {want!r}, check\n"
        "assert 'scipy' not in sys.modules and 'torch' not in sys.modules\n"
    )
    assert _loaded_after(code) == ["cv2"]  # the PNG decoder, and nothing else heavy


def test_creating_a_component_loads_only_what_it_needs():
    loaded = _loaded_after("import fusionodom; fusionodom.create_fuser('kalman')")
    assert "filterpy" in loaded
    assert "gtsam" not in loaded and "torch" not in loaded


def test_heavy_names_resolve_on_access():
    import fusionodom
    from fusionodom.estimators.doppler import DopplerEstimator
    from fusionodom.pipeline.pipeline import Pipeline

    assert fusionodom.Pipeline is Pipeline
    assert fusionodom.estimators.DopplerEstimator is DopplerEstimator
    assert "Pipeline" in dir(fusionodom)
    with pytest.raises(AttributeError):
        fusionodom.NoSuchThing  # noqa: B018


def test_lazy_entry_is_filled_by_the_modules_own_decorator():
    import fusionodom
    from fusionodom.fusers.softmax import SoftmaxFuser
    from fusionodom.registry import FUSERS

    assert FUSERS.get("softmax") is SoftmaxFuser
    assert SoftmaxFuser.registered_name == "softmax"
    assert type(fusionodom.create_fuser("softmax")) is SoftmaxFuser


def test_lazy_registry_entries_keep_close_match_errors():
    r = Registry("estimator")
    r.register_lazy(
        "correlative", "fusionodom.estimators.correlative.estimator:CorrelativeEstimator"
    )
    r.register_lazy("doppler", "fusionodom.estimators.doppler.estimator:DopplerEstimator")
    assert r.names() == ["correlative", "doppler"]
    assert not r.is_loaded("doppler")
    with pytest.raises(RegistryError, match="Did you mean 'doppler'"):
        r.get("dopler")


def test_lazy_entry_clash_and_bad_specs():
    r = Registry("fuser")
    r.register_lazy("a", "json:dumps")
    with pytest.raises(RegistryError, match="already registered"):
        r.register_lazy("a", "json:loads")
    with pytest.raises(RegistryError, match="already registered"):
        r.register("a")(dict)
    assert r.get("a") is json.dumps
    with pytest.raises(RegistryError, match="module:attribute"):
        r.register_lazy("b", "json.dumps")
    r.register_lazy("c", "json:no_such_attribute")
    with pytest.raises(RegistryError, match="no attribute"):
        r.get("c")


def test_missing_third_party_package_names_the_fix(monkeypatch):
    monkeypatch.setitem(sys.modules, "gtsam", None)  # import gtsam -> ModuleNotFoundError
    monkeypatch.delitem(sys.modules, "fusionodom.fusers.pose_graph", raising=False)
    r = Registry("fuser")
    r.register_lazy("pose-graph", "fusionodom.fusers.pose_graph:PoseGraphFuser")
    with pytest.raises(MissingDependencyError, match="pip install gtsam"):
        r.get("pose-graph")
