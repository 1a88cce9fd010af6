"""What the printer, the tube and the silicone ask of the mould (SI units: m, kg/m^3, degrees for the draft)."""
from __future__ import annotations

from dataclasses import dataclass, replace

MM = 1e-3

# The seed gives the silicone's stiffness (E = 0.674 MPa, mu = 0.48, seed 1.3) but not its density. 1070 kg/m^3 is
# an estimate: platinum-cure casting silicones of that stiffness (Ecoflex, Dragon Skin families) list a specific
# gravity of 1.07-1.08. Pass --density for the silicone actually used.
SILICONE_DENSITY_ESTIMATE = 1070.0


@dataclass(frozen=True)
class MouldOptions:
    """Printing and casting options of a mould: tube, walls, nozzle, draft (deg), shell, keys, bolts, pour and vent
    holes (m), silicone density (kg/m^3).
    """
    tube_od: float = 4 * MM          # outer diameter of the supply tube glued into the inlet
    min_wall: float = 0.8 * MM       # thinnest wall the printer (and the cast silicone) holds
    nozzle: float = 0.4 * MM         # printer nozzle: no rib narrower than this
    density: float = SILICONE_DENSITY_ESTIMATE
    density_given: bool = False      # False: the casting sheet labels the density an estimate
    draft_deg: float = 1.0           # lean of the core and groove-rib faces that slide out of the silicone
    shell: float = 3 * MM            # floor, lid and tray wall thickness
    rim: float = 8 * MM              # body-mould wall around the cavity: carries the keys and the bolts
    clearance: float = 0.2 * MM      # radial play of keys in their sockets and of the port pin in its hole
    bolt_d: float = 3.4 * MM         # clearance hole for M3 bolts
    key_d: float = 4 * MM            # registration key (pin on the lid, socket in the body mould)
    key_h: float = 3 * MM
    pour_d: float = 6 * MM           # pour hole in the lid, over the tip end
    vent_d: float = 1.5 * MM         # vent holes in the lid, either side of the passage rib in every gap
    guide: float = 3 * MM            # tray wall above the base layer that seats the cast body
    port_depth: float | None = None  # tube socket depth into the inlet end (None: half the end length)
    head: float = 2 * MM             # port pin head thickness (stops it at the right depth)

    def with_(self, **changes) -> "MouldOptions":
        """A copy with the given options replaced (lengths in m)."""
        return replace(self, **changes)
