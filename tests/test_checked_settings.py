"""errors.setting / CheckedSettings: allowed values declared once, checked by one rule."""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

from fusionodom.errors import Allowed, CheckedSettings, ConfigError, setting


@dataclass(frozen=True, kw_only=True)
class _Demo(CheckedSettings):
    count: int = setting(20, at_least=3, integer=True)
    frac: float = setting(0.5, at_least=0, below=1)
    scale: float | None = setting(None, above=0, optional=True)
    mode: str = setting("a", choices=("a", "b"))
    free: float = -1.0


@dataclass(frozen=True, kw_only=True)
class _Labelled(CheckedSettings):
    option_label: ClassVar[str] = "demo option"

    width: float = setting(1.0, above=0, at_most=8, note="pixels")


def test_defaults_and_values_in_range_are_accepted():
    d = _Demo(count=np.int64(3), frac=0.0, scale=np.float32(2.0), mode="b", free=float("nan"))
    assert (d.count, d.frac, d.mode) == (3, 0.0, "b")
    assert _Demo() == _Demo(count=20, frac=0.5, scale=None, mode="a", free=-1.0)


@pytest.mark.parametrize(
    ("kw", "message"),
    [
        ({"count": 2}, r"^_Demo\.count must be an integer >= 3, got 2$"),
        ({"count": 3.0}, r"^_Demo\.count must be an integer >= 3, got 3\.0$"),
        ({"count": True}, r"^_Demo\.count must be an integer >= 3, got True$"),
        ({"frac": 1.0}, r"^_Demo\.frac must be a finite number in \[0, 1\), got 1\.0$"),
        ({"frac": float("nan")}, r"^_Demo\.frac must be a finite number in \[0, 1\), got nan$"),
        ({"frac": "0.5"}, r"^_Demo\.frac must be a finite number in \[0, 1\), got '0\.5'$"),
        ({"scale": 0}, r"^_Demo\.scale must be a positive finite number or None, got 0$"),
        ({"scale": float("inf")}, r"^_Demo\.scale must be a positive finite number or None"),
        ({"mode": "c"}, r"^_Demo\.mode must be one of: a, b \(got 'c'\)$"),
    ],
)
def test_a_refusal_names_the_class_field_range_and_value(kw, message):
    with pytest.raises(ConfigError, match=message):
        _Demo(**kw)


def test_the_label_and_note_are_said():
    _Labelled(width=8)
    with pytest.raises(ConfigError, match=r"^demo option width must be a finite number in "
                       r"\(0, 8\] \(pixels\), got 8\.5$"):
        _Labelled(width=8.5)


def test_one_bound_of_each_side_at_most():
    with pytest.raises(TypeError):
        Allowed(at_least=0, above=0)
    with pytest.raises(TypeError):
        Allowed(at_most=1, below=1)
