# athena-fem material library.
#
# Units (the Abaqus mm system, see DESIGN.md): E and yield_strength in MPa,
# density in tonne/mm³ (1 g/cm³ = 1.0e-9 tonne/mm³), nu dimensionless.
# Every entry is isotropic linear elastic at room temperature (~20-23 °C).
#
# yield_basis says what `yield_strength` means for that entry: a guaranteed
# minimum from a product standard, a typical handbook value, a polymer's
# tensile stress at yield, or a composite's first-ply failure stress. They are
# not interchangeable: minimums are design values, typical values are not.
#
# Write floats with a decimal point and a signed exponent (2.70e-9): YAML 1.1
# (PyYAML) reads 1e-9 as a string, which the loader rejects.

materials:
  - id: aluminium-6061-t6
    name: Aluminium 6061-T6
    E: 68900.0
    nu: 0.33
    density: 2.70e-9
    yield_strength: 276.0
    yield_basis: 0.2 % offset tensile yield, typical value
    source: >-
      ASM Aerospace Specification Metals / MatWeb datasheet "Aluminum 6061-T6;
      6061-T651" (E 68.9 GPa, nu 0.33, 2.70 g/cm³, Rp0.2 276 MPa)

  - id: aluminium-7075-t6
    name: Aluminium 7075-T6
    E: 71700.0
    nu: 0.33
    density: 2.81e-9
    yield_strength: 503.0
    yield_basis: 0.2 % offset tensile yield, typical value
    source: >-
      ASM Aerospace Specification Metals / MatWeb datasheet "Aluminum 7075-T6;
      7075-T651" (E 71.7 GPa, nu 0.33, 2.81 g/cm³, Rp0.2 503 MPa)

  - id: steel-s235
    name: Structural steel S235 (EN 10025-2), t <= 16 mm
    E: 210000.0
    nu: 0.30
    density: 7.85e-9
    yield_strength: 235.0
    yield_basis: minimum upper yield strength ReH for nominal thickness <= 16 mm
    source: >-
      EN 10025-2:2019 (ReH >= 235 MPa, t <= 16 mm); E, nu from
      EN 1993-1-1 §3.2.6; density 7850 kg/m³ (EN 1991-1-1 Annex A)

  - id: steel-s355
    name: Structural steel S355 (EN 10025-2), t <= 16 mm
    E: 210000.0
    nu: 0.30
    density: 7.85e-9
    yield_strength: 355.0
    yield_basis: minimum upper yield strength ReH for nominal thickness <= 16 mm
    source: >-
      EN 10025-2:2019 (ReH >= 355 MPa, t <= 16 mm); E, nu from
      EN 1993-1-1 §3.2.6; density 7850 kg/m³ (EN 1991-1-1 Annex A)

  - id: stainless-304
    name: Austenitic stainless steel 304 (1.4301, X5CrNi18-10), annealed bar
    E: 200000.0
    nu: 0.30
    density: 7.90e-9
    yield_strength: 190.0
    yield_basis: minimum 0.2 % proof strength Rp0.2, solution-annealed bar
    source: >-
      EN 10088-3:2014 (1.4301 bar, +AT: Rp0.2 >= 190 MPa); density 7.9 kg/dm³
      and E 200 GPa from EN 10088-1:2014 Annex A; nu 0.3 from EN 1993-1-4 §2.1

  - id: stainless-316l
    name: Austenitic stainless steel 316L (1.4404, X2CrNiMo17-12-2), annealed bar
    E: 200000.0
    nu: 0.30
    density: 8.00e-9
    yield_strength: 200.0
    yield_basis: minimum 0.2 % proof strength Rp0.2, solution-annealed bar
    source: >-
      EN 10088-3:2014 (1.4404 bar, +AT: Rp0.2 >= 200 MPa); density 8.0 kg/dm³
      and E 200 GPa from EN 10088-1:2014 Annex A; nu 0.3 from EN 1993-1-4 §2.1

  - id: stainless-17-4ph-h1025
    name: Precipitation-hardening stainless 17-4PH (1.4542), condition H1025
    E: 196500.0
    nu: 0.27
    density: 7.81e-9
    yield_strength: 1000.0
    yield_basis: minimum 0.2 % offset yield, condition H1025 (145 ksi)
    source: >-
      ASTM A564/A564M, condition H1025 (Rp0.2 >= 145 ksi = 1000 MPa);
      AK Steel 17-4 PH product data bulletin (E 28.5e6 psi = 196.5 GPa,
      0.282 lb/in³ = 7.81 g/cm³); nu 0.27 MatWeb "17-4PH H1025"

  - id: titanium-ti-6al-4v
    name: Titanium Ti-6Al-4V, grade 5, annealed
    E: 113800.0
    nu: 0.342
    density: 4.43e-9
    yield_strength: 880.0
    yield_basis: 0.2 % offset tensile yield, typical value (ASTM B348 grade 5 min. 828 MPa)
    source: >-
      ASM Aerospace Specification Metals / MatWeb datasheet "Titanium
      Ti-6Al-4V (Grade 5), Annealed" (E 113.8 GPa, nu 0.342, 4.43 g/cm³,
      Rp0.2 880 MPa)

  - id: peek-unfilled
    name: PEEK, unfilled (Victrex PEEK 450G)
    E: 3700.0
    nu: 0.40
    density: 1.30e-9
    yield_strength: 98.0
    yield_basis: >-
      tensile stress at yield (ISO 527, 23 °C, 50 mm/min); polymers creep, so a
      long-term allowable is well below this
    source: >-
      Victrex PEEK 450G product datasheet (ISO 527 tensile modulus 3.7 GPa,
      tensile strength at yield 98 MPa, ISO 1183 density 1.30 g/cm³);
      nu 0.40 is not on the datasheet: typical value for
      unfilled PEEK, an assumption

  - id: pom-c
    name: POM-C, acetal copolymer, unfilled (Ensinger TECAFORM AH natural)
    E: 2800.0
    nu: 0.35
    density: 1.41e-9
    yield_strength: 67.0
    yield_basis: >-
      tensile stress at yield (ISO 527, 23 °C, 50 mm/min); creep governs
      long-term loads
    source: >-
      Ensinger TECAFORM AH natural datasheet (ISO 527 modulus 2800 MPa, yield
      stress 67 MPa, density 1.41 g/cm³); nu 0.35 is not on the datasheet:
      typical value for acetal, an assumption

  - id: cfrp-quasi-isotropic
    name: Carbon-fibre/epoxy tube, quasi-isotropic [0/+45/-45/90]s, AS4/3501-6, Vf 0.63
    E: 56700.0
    nu: 0.286
    density: 1.60e-9
    yield_strength: 338.0
    yield_basis: >-
      not a yield: first-ply failure stress under in-plane uniaxial tension
      (max-stress criterion, transverse cracking of the 90° plies); first-ply
      failure in compression is 435 MPa. Brittle: use with a knock-down
    source: >-
      Classical laminate theory for [0/+45/-45/90]s from the AS4/3501-6 ply
      properties of Daniel & Ishai, Engineering Mechanics of Composite
      Materials, 2nd ed., ply property table (E1 142 GPa, E2 10.3 GPa, G12 7.2 GPa,
      nu12 0.27, F1t 2280, F1c 1440, F2t 57, F2c 228, F6 71 MPa); density by
      rule of mixtures (AS4 fibre 1.79, 3501-6 resin 1.265 g/cm³). Isotropic
      in-plane idealisation of the tube wall; through-thickness properties
      and a supplier's lower Vf are not represented: use an inline spec with
      the tube maker's data when you have it
