"""Design floor: what a design file may say, reading it, and its symbolic side."""

from mrverify.design.api import design_from_tables, design_from_toml, designs_equal, make_design
from mrverify.design.errors import DesignError
from mrverify.design.load import EMBEDDED_DEFAULT, load_design, load_design_bytes, load_embedded
from mrverify.design.schema import Design, HalfSpaces

__all__ = ["Design", "DesignError", "HalfSpaces", "EMBEDDED_DEFAULT", "load_design",
           "load_design_bytes", "load_embedded", "design_from_tables", "design_from_toml",
           "designs_equal", "make_design"]
