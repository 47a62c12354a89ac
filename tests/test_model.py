"""Biped loading, parameters read back, angle conventions and the foot exchange."""

from __future__ import annotations

import numpy as np
import pytest

from pinbiped import Biped, ModelError
from pinbiped.model import exchange_angles, exchange_rates

from .conftest import TABLE1


def test_links_read_back_table1(biped: Biped) -> None:
    for key, values in TABLE1.items():
        got = [getattr(link, key) for link in biped.links]
        np.testing.assert_allclose(got, values, atol=1e-12, err_msg=key)


def test_rod_variant_inertias(rod_biped: Biped) -> None:
    got = [link.inertia for link in rod_biped.links]
    np.testing.assert_allclose(got, [0.00675, 0.0135, 0.0135, 0.00675], atol=1e-12)


def test_two_models(biped: Biped) -> None:
    assert (biped.model.nq, biped.model.nv) == (4, 4)
    assert (biped.impact_model.nq, biped.impact_model.nv) == (6, 6)


def test_standing_posture_is_zero_joint_angles(biped: Biped) -> None:
    np.testing.assert_allclose(biped.to_absolute(np.zeros(4)), [0, 0, np.pi, np.pi], atol=1e-12)
    pts = biped.points(np.array([0, 0, np.pi, np.pi]))
    np.testing.assert_allclose(pts[:, 1], [0, 0.45, 0.9, 0.45, 0.0], atol=1e-12)


def test_absolute_joint_round_trip_and_link_directions(biped: Biped) -> None:
    rng = np.random.default_rng(3)
    for _ in range(10):
        theta = rng.uniform(-1, 1, 4) + np.array([0, 0, np.pi, np.pi])
        np.testing.assert_allclose(biped.to_absolute(biped.to_joint(theta)), theta, atol=1e-12)
        pts = biped.points(theta)
        d = np.diff(pts, axis=0)
        # Link i points along (sin θ_i, cos θ_i), benchmark conventions.
        np.testing.assert_allclose(
            d / 0.45, np.column_stack([np.sin(theta), np.cos(theta)]), atol=1e-12
        )
        # Knee flexion: stance knee θ2 - θ1 is the joint angle q2.
        assert np.isclose(biped.to_joint(theta)[1], theta[1] - theta[0])


def test_foot_exchange_branch_and_geometry(biped: Biped) -> None:
    a = np.arcsin(0.175 / 0.9)
    theta = np.array([a, a, np.pi - a, np.pi - a])  # straight legs at touchdown
    after = exchange_angles(theta)
    np.testing.assert_allclose(after, [-a, -a, np.pi + a, np.pi + a], atol=1e-12)
    # No link turns a full revolution: every angle changes by less than π.
    assert np.all(np.abs(after - theta) < np.pi)
    # The new swing toe is where the old stance ankle was, seen from the new stance toe.
    np.testing.assert_allclose(biped.toe(after), -biped.toe(theta), atol=1e-12)
    np.testing.assert_allclose(exchange_angles(after), theta, atol=1e-12)  # an involution
    np.testing.assert_allclose(exchange_rates([1, 2, 3, 4]), [4, 3, 2, 1])


@pytest.mark.parametrize(
    ("xml", "words"),
    [
        ("<robot name='x'><link name='a'/", "malformed XML"),
        (
            "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='revolute'>"
            "<parent link='a'/><child link='b'/><axis xyz='0 1 0'/>"
            "<limit lower='-1' upper='1' effort='1' velocity='1'/></joint></robot>",
            "exactly 4 revolute joints",
        ),
    ],
)
def test_bad_urdfs_are_refused(xml: str, words: str) -> None:
    with pytest.raises(ModelError, match=words):
        Biped(xml)


def _edited(old: str, new: str) -> str:
    from pinbiped.paths import shipped_urdf

    xml = shipped_urdf().read_text()
    assert old in xml
    return xml.replace(old, new, 1)


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        (
            '<link name="stance_foot"/>',
            '<link name="stance_foot"><inertial><mass value="1.0"/>'
            '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>',
            "root link",
        ),
        ('iyy="0.067"', 'iyy="-0.067"', "principal moments"),
        ('izz="0.00067"', 'izz="0.5"', "triangle inequality"),
        ('<mass value="0.4"/>', '<mass value="0.0"/>', "expected > 0"),
    ],
)
def test_unphysical_links_are_refused(old: str, new: str, words: str) -> None:
    with pytest.raises(ModelError, match=words):
        Biped(_edited(old, new))


def test_binary_file_is_refused(tmp_path) -> None:
    path = tmp_path / "b.urdf"
    path.write_bytes(bytes(range(256)))
    with pytest.raises(ModelError, match="not a UTF-8 text file"):
        Biped.from_urdf(path)


def test_extra_masses_are_scaled_alone(biped: Biped) -> None:
    """A hip mass is an extra link; scaling it leaves the legs and the rest of the model be."""
    from dataclasses import replace

    import pinocchio as pin

    from pinbiped.urdf import PRESETS, biped_urdf

    assert biped.extra_links == set()  # Table 1: the four links alone
    heavy = Biped(biped_urdf(replace(PRESETS["table1"], name="hip5", hip_mass=5.0)), "hip5")
    assert heavy.extra_links == {"hip_mass"}
    lighter = heavy.with_extra_masses(0.25)
    assert lighter.extra_links == {"hip_mass"}
    assert lighter.total_mass == pytest.approx(biped.total_mass + 1.25, abs=1e-12)
    # The hip mass is merged into the stance thigh, the link it is fixed to; the rest as is.
    assert [lighter.links[i] for i in (0, 2, 3)] == [heavy.links[i] for i in (0, 2, 3)]
    assert lighter.links[1].mass == pytest.approx(biped.links[1].mass + 1.25, abs=1e-12)
    q, v, a = np.array([0.1, -0.2, 0.3, 0.4]), np.ones(4), np.zeros(4)
    # RNEA is linear in the masses: the torque of 1/4 of the hip mass, by interpolation.
    tau = [pin.rnea(b.model, b.data, q, v, a).copy() for b in (biped, lighter, heavy)]
    assert np.allclose(tau[1], 0.75 * tau[0] + 0.25 * tau[2], atol=1e-12)


def test_scaled_inertials_scale_mass_and_inertia_of_the_named_links_alone() -> None:
    from lxml import etree

    from pinbiped.model_class import scaled_inertials
    from pinbiped.urdf import PRESETS, biped_urdf

    xml = biped_urdf(PRESETS["table1"])  # every link with a mass, an inertia and an origin
    out = etree.fromstring(scaled_inertials(xml, {"stance_thigh"}, 0.25).encode())
    before = etree.fromstring(xml.encode())
    for link_before, link in zip(before.findall("link"), out.findall("link"), strict=True):
        factor = 0.25 if link.get("name") == "stance_thigh" else 1.0
        for tag in ("mass", "inertia"):
            old, new = link_before.find(f"inertial/{tag}"), link.find(f"inertial/{tag}")
            if old is None:
                continue
            for key, value in old.attrib.items():
                assert float(new.get(key)) == pytest.approx(factor * float(value), abs=1e-15)
        origin = link_before.find("inertial/origin")
        if origin is not None:  # the centre of mass stays where it was
            assert link.find("inertial/origin").attrib == origin.attrib
