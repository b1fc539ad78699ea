"""The std140 LightBlock bytes, field by field."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from codegen.errors import RenderError
from codegen.ir import LightSpec
from renderer.camera import look_at
from renderer.lights import LIGHT_SIZE, pack_light, pack_lights


def _fields(data: bytes, base: int = 0) -> dict:
    return {
        "position": struct.unpack_from("<3f", data, base + 0),
        "type": struct.unpack_from("<i", data, base + 12)[0],
        "direction": struct.unpack_from("<3f", data, base + 16),
        "enabled": struct.unpack_from("<i", data, base + 28)[0],
        "intensity": struct.unpack_from("<3f", data, base + 32),
        "spot_cutoff": struct.unpack_from("<f", data, base + 44)[0],
        "spot_exponent": struct.unpack_from("<f", data, base + 48)[0],
        "attenuation": struct.unpack_from("<3f", data, base + 52),
    }


def test_spot_light_fields_at_their_offsets():
    light = LightSpec(id="s", kind="spot", position=(1.0, 2.0, 3.0), direction=(0.0, -2.0, 0.0),
                      intensity=(0.5, 0.25, 1.0), attenuation=(1.0, 0.1, 0.01), cutoff_deg=60.0, exponent=8.0)
    data = pack_light(light)
    assert len(data) == LIGHT_SIZE == 64
    f = _fields(data)
    assert f["position"] == (1.0, 2.0, 3.0)
    assert f["type"] == 2
    assert f["direction"] == (0.0, -1.0, 0.0)           # normalised
    assert f["enabled"] == 1
    assert f["intensity"] == (0.5, 0.25, 1.0)
    assert f["spot_cutoff"] == pytest.approx(0.5)        # cos 60°
    assert f["spot_exponent"] == 8.0
    assert f["attenuation"] == pytest.approx((1.0, 0.1, 0.01))


def test_types_and_disabled_flag():
    assert _fields(pack_light(LightSpec(id="d", kind="directional")))["type"] == 0
    point = _fields(pack_light(LightSpec(id="p", kind="point", enabled=False)))
    assert point["type"] == 1
    assert point["enabled"] == 0
    assert point["spot_cutoff"] == pytest.approx(-1.0)   # 180°: no cone


def test_view_space_moves_position_and_turns_direction():
    view = look_at((0, 0, 5), (0, 0, 0))
    light = LightSpec(id="p", kind="spot", position=(0.0, 1.0, 0.0), direction=(1.0, 0.0, 0.0))
    f = _fields(pack_light(light, view))
    assert f["position"] == pytest.approx((0.0, 1.0, -5.0))
    assert f["direction"] == pytest.approx((1.0, 0.0, 0.0))
    view = look_at((5, 0, 0), (0, 0, 0))
    f = _fields(pack_light(light, view))
    assert f["direction"] == pytest.approx((0.0, 0.0, 1.0), abs=1e-6)


def test_block_is_padded_to_capacity_and_counts_lights():
    lights = [LightSpec(id="a", position=(1, 0, 0)), LightSpec(id="b", position=(2, 0, 0)),
              LightSpec(id="c", position=(3, 0, 0))]
    data, count = pack_lights(lights, 4)
    assert len(data) == 4 * 64
    assert count == 3
    assert _fields(data, 128)["position"] == (3.0, 0.0, 0.0)
    assert data[192:] == bytes(64)
    data, count = pack_lights(lights, 2)
    assert (len(data), count) == (128, 2)
    assert _fields(data, 64)["position"] == (2.0, 0.0, 0.0)


def test_cutoff_is_cosine_of_half_angle():
    data = pack_light(LightSpec(id="s", kind="spot", cutoff_deg=30.0))
    assert _fields(data)["spot_cutoff"] == pytest.approx(math.cos(math.radians(30.0)), abs=1e-7)
    assert np.isfinite(_fields(data)["spot_cutoff"])


def test_a_light_beyond_the_32_bit_float_range_is_a_render_error_naming_it():
    with pytest.raises(RenderError) as info:
        pack_light(LightSpec(id="far", position=(0.0, 1e39, 0.0)))
    assert info.value.message == "light 'far': position component 1e+39 does not fit a 32-bit float (max 3.4e38)"
    assert info.value.diagnostics[0].node == "far"
    with pytest.raises(RenderError, match="exponent value about 1e\\+400 does not fit"):
        pack_light(LightSpec(id="sharp", kind="spot", exponent=10**400))


def test_the_largest_32_bit_float_packs_as_itself():
    top = float(np.finfo(np.float32).max)
    assert _fields(pack_light(LightSpec(id="edge", position=(top, -top, 0.0))))["position"] == (top, -top, 0.0)


def test_a_view_space_position_beyond_the_range_is_held_at_the_largest_float():
    top = float(np.finfo(np.float32).max)
    view = np.eye(4)
    view[0, 3] = top  # moves a light already at the top of the range past it
    assert _fields(pack_light(LightSpec(id="edge", position=(top, 0.0, 0.0)), view))["position"][0] == top
