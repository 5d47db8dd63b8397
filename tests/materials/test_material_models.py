"""Material documents: the paper's derived numbers, validation messages, round trips."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st
from pydantic import TypeAdapter

from granular_cli.errors import MaterialError
from granular_cli.materials import (
    ContactPair,
    LinearElastic,
    Material,
    MooneyRivlin,
    NeoHookean,
    friction,
    parse_material,
    shipped_material,
)


def test_dm60_paper_numbers():
    dm60 = shipped_material("DM60")
    assert isinstance(dm60, MooneyRivlin)
    assert dm60.G0_MPa == pytest.approx(0.834, abs=1e-12)  # 2(C10 + C01), paper section 3
    assert dm60.K0_MPa == pytest.approx(2 / 0.0482, rel=1e-14)
    assert round(dm60.K0_MPa, 2) == 41.49
    # the equivalent initial Young's modulus reproduces the measured E0 = 2.49 MPa within 0.5 %
    assert dm60.E0_MPa == pytest.approx(dm60.E0_measured_MPa, rel=5e-3)
    assert dm60.nu0 == pytest.approx(0.4900, abs=1e-4)


def test_verowhite_paper_numbers():
    vw = shipped_material("verowhite")  # names are case-insensitive
    assert isinstance(vw, LinearElastic)
    assert (vw.E_MPa, vw.nu) == (2000.0, 0.4)
    assert vw.G0_MPa == pytest.approx(2000 / 2.8)
    assert vw.K0_MPa == pytest.approx(2000 / 0.6)
    assert (vw.E0_MPa, vw.nu0) == (2000.0, 0.4)


@given(E=st.floats(1e-3, 1e5), nu=st.floats(-0.99, 0.499))
def test_linear_elastic_moduli_round_trip(E, nu):
    # E0/nu0 from the generic (G, K) formulas of the base class give back (E, nu)
    m = LinearElastic(name="x", E_MPa=E, nu=nu)
    g, k = m.G0_MPa, m.K0_MPa
    assert 9 * k * g / (3 * k + g) == pytest.approx(E, rel=1e-9)
    assert (3 * k - 2 * g) / (2 * (3 * k + g)) == pytest.approx(nu, rel=1e-9, abs=1e-12)


@given(c10=st.floats(1e-3, 10), c01=st.floats(-0.5, 10), d1=st.floats(1e-4, 10))
def test_mooney_rivlin_initial_poisson_in_range(c10, c01, d1):
    if c10 + c01 <= 1e-6:
        return
    m = MooneyRivlin(name="x", C10_MPa=c10, C01_MPa=c01, D1_per_MPa=d1)
    assert -1 < m.nu0 < 0.5
    assert m.E0_MPa == pytest.approx(2 * m.G0_MPa * (1 + m.nu0))


GOOD = {
    "linear-elastic": dict(E_MPa=10.0, nu=0.3),
    "mooney-rivlin": dict(C10_MPa=0.1, C01_MPa=0.1, D1_per_MPa=0.1),
    "neo-hookean": dict(C10_MPa=0.1, D1_per_MPa=0.1),
}


@pytest.mark.parametrize(
    "model, field, value, expected",
    [
        ("linear-elastic", "nu", 0.6, "nu = 0.6 is outside (-1, 0.5)"),
        ("linear-elastic", "nu", 0.5, "nu = 0.5 is outside (-1, 0.5)"),
        ("linear-elastic", "nu", -1.0, "nu = -1 is outside (-1, 0.5)"),
        ("linear-elastic", "E_MPa", 0.0, "E_MPa = 0 must be > 0"),
        ("linear-elastic", "E_MPa", math.inf, "E_MPa = inf is not a finite number"),
        ("linear-elastic", "density_g_cm3", -1.2, "density_g_cm3 = -1.2 must be > 0"),
        ("mooney-rivlin", "D1_per_MPa", 0.0, "D1_per_MPa = 0 must be > 0"),
        ("mooney-rivlin", "C01_MPa", -0.2, "C10_MPa + C01_MPa = -0.1 must be > 0"),
        ("mooney-rivlin", "C10_MPa", math.nan, "C10_MPa = nan is not a finite number"),
        ("mooney-rivlin", "E0_measured_MPa", -2.0, "E0_measured_MPa = -2 must be > 0"),
        ("neo-hookean", "C10_MPa", -0.1, "C10_MPa = -0.1 must be > 0"),
        ("neo-hookean", "D1_per_MPa", -1.0, "D1_per_MPa = -1 must be > 0"),
        ("neo-hookean", "C10_MPa", "soft", "C10_MPa: Input should be a valid number"),
        ("neo-hookean", "E_MPa", 3.0, "E_MPa: Extra inputs are not permitted"),
        # unphysical though each field is in its own range: K0 = 2/D1 = 2e-300 MPa (ν0 = −1.0000)
        ("mooney-rivlin", "D1_per_MPa", 1e300, "initial K0 = 2e-300 MPa from these parameters is outside"),
        ("neo-hookean", "C10_MPa", 1e-300, "initial G0 = 2e-300 MPa from these parameters is outside"),
        ("linear-elastic", "E_MPa", 1.7e308, "initial G0 = 6.538e+307 MPa from these parameters is outside"),
        # numbers must be numbers: not read as 1 and 100
        ("linear-elastic", "E_MPa", True, "E_MPa: Input should be a valid number"),
        ("linear-elastic", "E_MPa", "100", "E_MPa: Input should be a valid number"),
        ("linear-elastic", "name", "a\x1b[31mRED", "holds '\\x1b'; valid: printable characters"),
        ("linear-elastic", "name", "a/b", "holds '/'"),
    ],
)
def test_bad_entries_name_field_and_bound(model, field, value, expected):
    data = dict(name="Bad", model=model, **GOOD[model])
    data[field] = value
    with pytest.raises(MaterialError) as info:
        parse_material(data)
    msg = str(info.value)
    assert expected in msg
    assert msg.startswith(f"material {data['name']!r}: ")
    assert "\n" not in msg


def test_direct_construction_raises_material_error_too():
    with pytest.raises(MaterialError, match=r"nu = 0.6 is outside \(-1, 0.5\)"):
        LinearElastic(name="x", E_MPa=1.0, nu=0.6)


def test_missing_field_and_unknown_model_are_named():
    with pytest.raises(MaterialError, match="D1_per_MPa: Field required"):
        parse_material(dict(name="x", model="neo-hookean", C10_MPa=1.0))
    with pytest.raises(MaterialError, match=r"model = 'ogden' is not known; valid: linear-elastic, mooney-rivlin, neo-hookean"):
        parse_material(dict(name="x", model="ogden"))


def test_models_are_frozen():
    m = NeoHookean(name="x", C10_MPa=1.0, D1_per_MPa=1.0)
    with pytest.raises(Exception):
        m.C10_MPa = 2.0
    assert m.model_copy(update={"notes": "n"}).notes == "n" and m.notes == ""


@pytest.mark.parametrize("model", sorted(GOOD))
def test_discriminated_union_round_trip(model):
    m = parse_material(dict(name="X", model=model, source="test", **GOOD[model]))
    again = TypeAdapter(Material).validate_python(m.model_dump())
    assert again == m and type(again) is type(m)
    assert parse_material(m.model_dump(mode="json")) == m
    assert m.summary()["parameters"] == GOOD[model]


def test_unsourced_entry_is_flagged():
    m = NeoHookean(name="x", C10_MPa=1.0, D1_per_MPa=1.0)
    assert not m.sourced and m.summary()["sourced"] is False
    assert NeoHookean(name="x", C10_MPa=1.0, D1_per_MPa=1.0, source="  ").source is None
    assert shipped_material("DM60").sourced


def test_friction_table_from_paper():
    assert friction("particle-particle") == 0.1
    assert friction("particle-fixture") == 0.1
    assert friction("Fixture-Particle") == 0.1  # either order, any case
    with pytest.raises(MaterialError, match="valid: particle-particle, particle-fixture"):
        friction("particle-floor")
    with pytest.raises(MaterialError, match="not of the form KIND-KIND"):
        friction("particle")


def test_contact_pair_validation():
    c = ContactPair(a="Particle", b="fixture", mu=0.3, source="s")
    assert c.kind == "particle-fixture" and friction("fixture-particle", [c]) == 0.3
    with pytest.raises(MaterialError, match="mu = -0.1 must be a finite number >= 0"):
        ContactPair(a="particle", b="fixture", mu=-0.1)


def test_a_file_naming_one_material_twice_is_refused_with_both_entries():
    from granular_cli.materials.catalogue import materials_from_document

    doc = {"material": [dict(name="Soft", model="linear-elastic", E_MPa=10.0, nu=0.3),
                        dict(name="soft", model="linear-elastic", E_MPa=20.0, nu=0.3)]}
    with pytest.raises(MaterialError, match=r"entries 1 \('Soft'\) and 2 \('soft'\) have the same name"):
        materials_from_document(doc, "two.toml")
