"""Tests for materials/: library contents against handbook values, lookup, inline specs.

Reference values are typed in here from the cited standards and datasheets (and
unit conversions done here), not read from the data file, so a typo in
library.yaml fails a test.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fem.errors import InputError
from materials import Material, get_material, list_materials, material_from_spec
from materials.lookup import _library, _validate_entry

PSI_TO_MPA = 6.894757e-3  # 1 psi = 6894.757 Pa
LB_PER_IN3_TO_G_PER_CM3 = 27.679905  # 1 lb/in³ = 27.68 g/cm³
G_PER_CM3 = 1.0e-9  # 1 g/cm³ in tonne/mm³

REQUIRED_IDS = (
    "aluminium-6061-t6",
    "aluminium-7075-t6",
    "steel-s235",
    "steel-s355",
    "stainless-304",
    "stainless-316l",
    "stainless-17-4ph-h1025",
    "titanium-ti-6al-4v",
    "peek-unfilled",
    "pom-c",
    "cfrp-quasi-isotropic",
)

# (id, E [MPa], nu, density [tonne/mm³], yield [MPa], reference)
HANDBOOK = [
    # ASM Aerospace Specification Metals, 6061-T6: 68.9 GPa, 0.33, 2.70 g/cm³, 276 MPa.
    ("aluminium-6061-t6", 68.9e3, 0.33, 2.70 * G_PER_CM3, 276.0),
    # ASM Aerospace Specification Metals, 7075-T6: 71.7 GPa, 0.33, 2.81 g/cm³, 503 MPa.
    ("aluminium-7075-t6", 71.7e3, 0.33, 2.81 * G_PER_CM3, 503.0),
    # EN 10025-2 ReH (t <= 16 mm); EN 1993-1-1 §3.2.6 E, nu; 7850 kg/m³.
    ("steel-s235", 210e3, 0.3, 7850e-12, 235.0),
    ("steel-s355", 210e3, 0.3, 7850e-12, 355.0),
    # EN 10088-3 annealed bar Rp0.2 min; EN 10088-1 E 200 GPa, 7.9 / 8.0 kg/dm³.
    ("stainless-304", 200e3, 0.3, 7.9 * G_PER_CM3, 190.0),
    ("stainless-316l", 200e3, 0.3, 8.0 * G_PER_CM3, 200.0),
    # ASTM A564 H1025: Rp0.2 >= 145 ksi; AK Steel: E 28.5e6 psi, 0.282 lb/in³.
    (
        "stainless-17-4ph-h1025",
        28.5e6 * PSI_TO_MPA,
        0.27,
        0.282 * LB_PER_IN3_TO_G_PER_CM3 * G_PER_CM3,
        145e3 * PSI_TO_MPA,
    ),
    # ASM Aerospace Specification Metals, Ti-6Al-4V annealed: 113.8 GPa, 0.342, 4.43, 880.
    ("titanium-ti-6al-4v", 113.8e3, 0.342, 4.43 * G_PER_CM3, 880.0),
    # Victrex PEEK 450G: ISO 527 3.7 GPa, yield 98 MPa, 1.30 g/cm³.
    ("peek-unfilled", 3.7e3, 0.40, 1.30 * G_PER_CM3, 98.0),
    # Ensinger TECAFORM AH natural: 2800 MPa, yield 67 MPa, 1.41 g/cm³.
    ("pom-c", 2.8e3, 0.35, 1.41 * G_PER_CM3, 67.0),
]


def test_every_required_material_present() -> None:
    ids = {m.id for m in list_materials()}
    missing = set(REQUIRED_IDS) - ids
    assert not missing, f"missing materials: {sorted(missing)}"


def test_list_materials_is_tuple_of_unique_materials() -> None:
    materials = list_materials()
    assert isinstance(materials, tuple)
    assert all(isinstance(m, Material) for m in materials)
    assert len({m.id for m in materials}) == len(materials)


@pytest.mark.parametrize(("material_id", "E", "nu", "density", "yield_strength"), HANDBOOK)
def test_values_match_handbook(
    material_id: str, E: float, nu: float, density: float, yield_strength: float
) -> None:
    m = get_material(material_id)
    assert m.E == pytest.approx(E, rel=0.01)
    assert m.nu == pytest.approx(nu, abs=0.005)
    assert m.density == pytest.approx(density, rel=0.01)
    assert m.yield_strength == pytest.approx(yield_strength, rel=0.01)


def test_structural_steel_yield_is_the_grade_number() -> None:
    # The grade name of EN 10025-2 steels *is* the minimum ReH in MPa (t <= 16 mm).
    assert get_material("steel-s235").yield_strength == 235.0
    assert get_material("steel-s355").yield_strength == 355.0


def test_pom_c_within_engineering_plastics_handbook_band() -> None:
    # Independent cross-check: Engineering Plastics Handbook (2006) Table 5.5, acetal
    # copolymer: specific gravity 1.41, tensile strength 65 MPa, tensile modulus 2.5 GPa.
    m = get_material("pom-c")
    assert m.density == pytest.approx(1.41e-9, rel=0.01)
    assert m.yield_strength == pytest.approx(65.0, rel=0.1)
    assert m.E == pytest.approx(2.5e3, rel=0.15)


def _quasi_isotropic_clt() -> tuple[float, float, float, float, float]:
    """[0/+45/-45/90]s laminate from AS4/3501-6 plies (Daniel & Ishai, 2nd ed.).

    Returns:
        (Ex [MPa], nu_xy, Gxy [MPa], first-ply failure in tension [MPa], in
        compression [MPa]),
        max-stress criterion, classical laminate theory (membrane A matrix only).
    """
    E1, E2, G12, nu12 = 142e3, 10.3e3, 7.2e3, 0.27
    F1t, F1c, F2t, F2c, F6 = 2280.0, 1440.0, 57.0, 228.0, 71.0
    nu21 = nu12 * E2 / E1
    d = 1.0 - nu12 * nu21
    Q = np.array([[E1 / d, nu12 * E2 / d, 0.0], [nu12 * E2 / d, E2 / d, 0.0], [0.0, 0.0, G12]])

    def strain_rotation(theta: float) -> np.ndarray:
        """Engineering-strain transformation, laminate axes -> ply axes."""
        c, s = math.cos(theta), math.sin(theta)
        return np.array(
            [[c * c, s * s, c * s], [s * s, c * c, -c * s], [-2 * c * s, 2 * c * s, c * c - s * s]]
        )

    angles = np.radians([0.0, 45.0, -45.0, 90.0])
    A = sum(strain_rotation(t).T @ Q @ strain_rotation(t) for t in angles) / len(angles)
    compliance = np.linalg.inv(A)
    Ex = 1.0 / compliance[0, 0]
    nu_xy = -compliance[0, 1] / compliance[0, 0]
    Gxy = 1.0 / compliance[2, 2]

    def first_ply_failure(sign: float) -> float:
        strain = compliance @ np.array([sign, 0.0, 0.0])
        worst = 0.0
        for t in angles:
            s1, s2, s6 = Q @ strain_rotation(t) @ strain
            worst = max(
                worst,
                s1 / F1t if s1 > 0 else -s1 / F1c,
                s2 / F2t if s2 > 0 else -s2 / F2c,
                abs(s6) / F6,
            )
        return 1.0 / worst

    return Ex, nu_xy, Gxy, first_ply_failure(1.0), first_ply_failure(-1.0)


def test_cfrp_matches_laminate_theory() -> None:
    Ex, nu_xy, Gxy, fpf_tension, fpf_compression = _quasi_isotropic_clt()
    m = get_material("cfrp-quasi-isotropic")
    assert m.E == pytest.approx(Ex, rel=0.005)
    assert m.nu == pytest.approx(nu_xy, abs=0.002)
    assert m.yield_strength == pytest.approx(min(fpf_tension, fpf_compression), rel=0.005)
    # Quasi-isotropic laminates are isotropic in-plane: CLT's Gxy equals E / (2 (1 + nu)).
    assert m.G == pytest.approx(Gxy, rel=0.005)
    # Rule of mixtures, Vf 0.63: AS4 fibre 1.79 g/cm³, 3501-6 resin 1.265 g/cm³.
    assert m.density == pytest.approx((0.63 * 1.79 + 0.37 * 1.265) * G_PER_CM3, rel=0.01)
    assert "first-ply failure" in m.yield_basis
    assert "[0/+45/-45/90]s" in m.name


def test_polymer_and_composite_yield_basis_is_stated() -> None:
    for material_id in ("peek-unfilled", "pom-c"):
        assert "tensile stress at yield" in get_material(material_id).yield_basis
    assert "H1025" in get_material("stainless-17-4ph-h1025").name


@pytest.mark.parametrize("material", list_materials(), ids=lambda m: m.id)
def test_every_entry_is_sourced_and_plausible(material: Material) -> None:
    assert len(material.source) > 20
    assert material.yield_basis
    assert material.id == material.id.lower()
    assert 100.0 <= material.E <= 500e3
    assert 5e-10 <= material.density <= 2e-8
    assert 0.0 < material.yield_strength < material.E / 10


@pytest.mark.parametrize("material", list_materials(), ids=lambda m: m.id)
def test_shear_modulus_from_E_and_nu(material: Material) -> None:
    assert material.G == pytest.approx(material.E / (2.0 * (1.0 + material.nu)), rel=1e-12)


def test_shear_modulus_against_handbook() -> None:
    # EN 1993-1-1 §3.2.6: G ≈ 81 000 MPa; ASM 6061-T6: shear modulus 26 GPa.
    assert get_material("steel-s355").G == pytest.approx(81_000.0, rel=0.005)
    assert get_material("aluminium-6061-t6").G == pytest.approx(26_000.0, rel=0.01)


def test_material_is_frozen() -> None:
    m = get_material("steel-s355")
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.E = 1.0  # type: ignore[misc]


@pytest.mark.parametrize(
    "spelling", ["ALUMINIUM-6061-T6", "Aluminium-6061-T6", " aluminium-6061-t6 "]
)
def test_lookup_is_case_insensitive(spelling: str) -> None:
    assert get_material(spelling) is get_material("aluminium-6061-t6")


def test_library_is_loaded_once() -> None:
    assert _library() is _library()


def test_unknown_id_suggests_close_match() -> None:
    with pytest.raises(InputError) as info:
        get_material("aluminum-6061-t6")
    assert info.value.fix is not None
    assert "did you mean 'aluminium-6061-t6'" in info.value.fix
    assert "known ids:" in info.value.fix
    assert "steel-s355" in info.value.fix
    assert info.value.where is None


def test_unknown_id_without_close_match_still_lists_ids() -> None:
    with pytest.raises(InputError) as info:
        get_material("unobtainium")
    assert "did you mean" not in str(info.value)
    assert "pom-c" in str(info.value)


def test_spec_with_library_id_and_where() -> None:
    assert material_from_spec("Steel-S355") is get_material("steel-s355")
    with pytest.raises(InputError, match=r"case\.yaml:7.*steel-s365") as info:
        material_from_spec("steel-s365", where="case.yaml:7")
    assert "did you mean 'steel-s355'" in str(info.value)


def test_inline_spec() -> None:
    m = material_from_spec(
        {"E": 70000, "nu": 0.33, "density": 2.70e-9, "yield": 250, "name": "my alloy"}, "c.yaml:3"
    )
    assert (m.E, m.nu, m.density, m.yield_strength, m.name) == (
        70000.0,
        0.33,
        2.70e-9,
        250.0,
        "my alloy",
    )
    assert m.G == pytest.approx(70000 / 2.66)
    assert "c.yaml:3" in m.source
    assert isinstance(m.E, float)


def test_inline_spec_accepts_yaml_string_exponent() -> None:
    # PyYAML reads `density: 1e-9` as the string "1e-9".
    m = material_from_spec({"E": 1000.0, "nu": 0.3, "density": "1e-9", "yield": 10.0})
    assert m.density == 1e-9
    assert m.name == "inline material"


@pytest.mark.parametrize(
    ("field", "value"),
    [("E", 0.0), ("E", -5.0), ("nu", 0.5), ("nu", -1.0), ("density", 0.0), ("yield", -1.0)],
)
def test_inline_spec_rejects_non_physical(field: str, value: float) -> None:
    spec = {"E": 70000.0, "nu": 0.33, "density": 2.7e-9, "yield": 250.0}
    spec[field] = value
    with pytest.raises(InputError) as info:
        material_from_spec(spec, where="case.yaml:12 (parts[0].material)")
    assert info.value.where == "case.yaml:12 (parts[0].material)"
    assert info.value.what.startswith(f"{field} ")
    assert f"field '{field}'" in str(info.value)


@pytest.mark.parametrize("value", [True, "soft", None, [1.0], float("nan")])
def test_inline_spec_rejects_non_numbers(value: object) -> None:
    spec = {"E": value, "nu": 0.33, "density": 2.7e-9, "yield": 250.0}
    with pytest.raises(InputError, match=r"here: .*'E'"):
        material_from_spec(spec, where="here")


def test_inline_spec_unknown_key_suggests() -> None:
    with pytest.raises(InputError, match=r"'densty'") as info:
        material_from_spec({"E": 1e3, "nu": 0.3, "densty": 1e-9, "yield": 5}, where="w")
    assert "did you mean 'density'" in str(info.value)
    assert info.value.where == "w"


def test_inline_spec_yield_strength_key_is_not_accepted() -> None:
    with pytest.raises(InputError, match=r"(?s)yield_strength.*did you mean 'yield'"):
        material_from_spec({"E": 1e3, "nu": 0.3, "density": 1e-9, "yield_strength": 5})


def test_inline_spec_missing_keys_named() -> None:
    with pytest.raises(InputError, match=r"missing field\(s\) 'density', 'yield'"):
        material_from_spec({"E": 1e3, "nu": 0.3}, where="w")


def test_spec_of_wrong_type() -> None:
    with pytest.raises(InputError, match="library id or a mapping"):
        material_from_spec(42, where="w")  # type: ignore[arg-type]
    with pytest.raises(InputError, match="'name' must be a string"):
        material_from_spec({"E": 1e3, "nu": 0.3, "density": 1e-9, "yield": 5, "name": 3})


GOOD_ENTRY = {
    "id": "test-metal",
    "name": "Test metal",
    "E": 70000.0,
    "nu": 0.33,
    "density": 2.7e-9,
    "yield_strength": 250.0,
    "yield_basis": "typical",
    "source": "made up for the test",
}


def test_library_entry_validation_accepts_good_entry() -> None:
    assert _validate_entry(GOOD_ENTRY, 0).G == pytest.approx(70000 / 2.66)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"E": 70.0}, "wrong units"),  # GPa instead of MPa
        ({"density": 2.7}, "wrong units"),  # g/cm³ instead of tonne/mm³
        ({"density": 2700.0}, "wrong units"),  # kg/m³
        ({"nu": 0.5}, "nu must lie"),
        ({"yield_strength": 0.0}, "yield_strength must be > 0"),
        ({"E": "70000"}, "must be a YAML number"),
        ({"id": "Test Metal"}, "lower-case and hyphenated"),
        ({"source": ""}, "'source' must be a non-empty string"),
        ({"colour": "grey"}, r"unknown \['colour'\]"),
    ],
)
def test_library_entry_validation_rejects(change: dict[str, object], message: str) -> None:
    with pytest.raises(InputError, match=message):
        _validate_entry({**GOOD_ENTRY, **change}, 3)


def test_library_entry_missing_field() -> None:
    entry = {k: v for k, v in GOOD_ENTRY.items() if k != "source"}
    with pytest.raises(InputError, match=r"missing \['source'\]"):
        _validate_entry(entry, 0)
