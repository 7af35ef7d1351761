import pytest

from fusionodom.errors import RegistryError
from fusionodom.registry import Registry


def test_register_create_and_list():
    r = Registry("widget")

    @r.register("alpha")
    class Alpha:
        def __init__(self, *, size=1):
            self.size = size

    assert r.create("alpha", size=3).size == 3
    assert r.names() == ["alpha"]
    assert Alpha.registered_name == "alpha"


def test_duplicate_is_error():
    r = Registry("widget")
    r.register("a")(dict)
    with pytest.raises(RegistryError, match="already registered"):
        r.register("a")(list)


def test_unknown_lists_close_matches():
    r = Registry("estimator")
    r.register("correlative")(dict)
    r.register("doppler")(dict)
    with pytest.raises(RegistryError, match="Did you mean 'correlative'") as exc:
        r.get("corelative")
    assert "Registered: correlative, doppler" in str(exc.value)


def test_global_registries_are_populated():
    import fusionodom
    from fusionodom.estimators.base import Estimator
    from fusionodom.fusers import Fuser

    # The built-in names are there, and each creates an object of that name and protocol
    # (an estimator that needs trained weights says so instead).
    assert {"correlative", "doppler", "dave"} <= set(fusionodom.list_estimators())
    assert {"softmax", "kalman", "pose-graph", "none"} <= set(fusionodom.list_fusers())
    for name in fusionodom.list_estimators():
        if name == "dave":
            with pytest.raises(fusionodom.ConfigError, match="checkpoint"):
                fusionodom.create_estimator(name)
            continue
        est = fusionodom.create_estimator(name)
        assert isinstance(est, Estimator) and est.name == name
    for name in fusionodom.list_fusers():
        fuser = fusionodom.create_fuser(name)
        assert isinstance(fuser, Fuser) and fuser.name == name
