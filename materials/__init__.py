"""Engineering materials for athena-fem: a validated data file plus a lookup.

Units mm-N-MPa-tonne-s: E and yield strength in MPa, density in tonne/mm³.

>>> from materials import get_material
>>> get_material("Aluminium-6061-T6").E
68900.0
"""

from materials.lookup import Material, get_material, list_materials, material_from_spec

__all__ = ["Material", "get_material", "list_materials", "material_from_spec"]
