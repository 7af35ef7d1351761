"""Converting only the bins inside the Cartesian image changes no pixel (issue 14).

The reference is the conversion of the whole row (every bin converted to float,
padded, remapped with the same table), written out here with OpenCV directly.
"""

import cv2
import numpy as np
import pytest
from conftest import make_scan

from fusionodom.radar.cartesian import (
    CartesianGeometry,
    cartesian_bins,
    polar_rows_to_cartesian,
    remap_table,
)


def _whole_row_reference(polar, azimuths, bin_size, offset, geo):
    polar = np.asarray(polar, dtype=np.float32)
    mx, my = remap_table(geo, np.ascontiguousarray(azimuths, np.float64).tobytes(),
                         polar.shape[1], float(bin_size), float(offset))
    padded = np.concatenate([polar[-1:], polar, polar[:1]], axis=0)
    return cv2.remap(padded, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT,
                     borderValue=0.0)


@pytest.mark.parametrize(
    ("size", "res", "bins", "bin_size", "offset"),
    [
        (64, 0.25, 400, 0.0438, 0.0),  # image reaches ~11 m of 17.5 m: cropped
        (64, 0.5, 400, 0.0438, 0.3),  # with a range offset
        (32, 0.1, 1000, 0.01, 0.0),  # corner exactly between bins of a fine grid
        (64, 1.0, 128, 0.25, 0.0),  # image beyond the last bin: nothing cropped
    ],
)
def test_cropped_conversion_is_bit_identical(size, res, bins, bin_size, offset):
    geo = CartesianGeometry(size=size, resolution=res)
    s = make_scan(azimuths=64, bins=bins, bin_size=bin_size, seed=3)
    polar = s.power.astype(np.float32) / 255.0
    ref = _whole_row_reference(polar, s.azimuths, bin_size, offset, geo)
    got = polar_rows_to_cartesian(polar, s.azimuths, bin_size, offset, geo)
    np.testing.assert_array_equal(got, ref)
    assert ref.any()


def test_cartesian_bins_covers_the_image_corner():
    geo = CartesianGeometry(size=256, resolution=0.25)
    w = cartesian_bins(geo, 3600, 0.0438, 0.0)
    corner_m = np.hypot(*(2 * [geo.centre * geo.resolution]))  # 45.1 m
    assert corner_m / 0.0438 < w < corner_m / 0.0438 + 4
    assert cartesian_bins(geo, 500, 0.0438, 0.0) == 500  # never more than the row has

