"""The training profiles' de-skew: what the masks are trained on is what runs without divergence."""

import dataclasses
import logging

import pytest

pytest.importorskip("torch")

import fusionodom  # noqa: E402
from fusionodom.estimators.learned.checkpoint import as_plain  # noqa: E402
from fusionodom.train import profile  # noqa: E402


def divergence_warnings(caplog, deskew):
    caplog.clear()
    with caplog.at_level(logging.WARNING):
        fusionodom.create_estimator("correlative", deskew=as_plain(deskew))
    return [r for r in caplog.records if "can diverge" in r.getMessage()]


@pytest.mark.parametrize("name", ["cpu", "paper"])
def test_mask_profiles_deskew_with_the_previous_estimate_and_the_refine_pass(name, caplog):
    # De-skewing with the previous estimate without the refine pass diverges after one
    # failed frame (campus test log: 75.9 % against 2.28 %, docs/results.md); the
    # estimator warns about that combination. Neither profile may train (and so run,
    # the checkpoint's settings being adopted at inference) with it.
    deskew = profile("mask", name).deskew
    assert deskew.active and deskew.velocity_source == "previous"
    assert deskew.refine
    assert divergence_warnings(caplog, deskew) == []
    # The same settings without refine do warn: the check above can fail.
    assert len(divergence_warnings(caplog, dataclasses.replace(deskew, refine=False))) == 1
