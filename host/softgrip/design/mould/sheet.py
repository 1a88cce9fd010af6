"""The casting sheet: how much silicone, in which order, and how it cures."""
from __future__ import annotations

from .options import MM
from .parts import Mould

MIX_MARGIN = 0.15  # extra mixed over the cavity volume: what stays in the cup and the pour hole


def casting_sheet(mould: Mould) -> str:
    """The casting sheet of a mould as Markdown (volumes in cm^3, masses in g)."""
    g, o = mould.geometry, mould.options
    body, base = mould.body_cavity().volume(), mould.base_cavity().volume()
    total, reference = body + base, mould.finger.silicone_volume
    rho = o.density
    density_note = "given" if o.density_given else ("estimate: the seed gives no density; platinum-cure silicones "
                                                    "of this stiffness list 1.07-1.08 g/cm^3; pass --density")
    z_port, r, depth = mould.port

    def row(what, v):
        return f"| {what} | {v * 1e6:.2f} | {v * rho * 1e3:.1f} | {v * rho * 1e3 * (1 + MIX_MARGIN):.0f} |"

    lines = [
        "# Casting sheet",
        "",
        f"Finger: W {g.width / MM:g}, b {g.airbag_length / MM:g}, a {g.airbag_width / MM:g}, H {g.airbag_depth / MM:g}, "
        f"n {g.n_airbags}, x {g.pitch / MM:g}, height {g.height / MM:g}, base layer {g.bottom / MM:g}, "
        f"groove {g.groove_width / MM:g} x {g.groove_depth / MM:g}, ends {g.end_length / MM:g}, "
        f"L {g.length / MM:g} mm.",
        f"Silicone density {rho / 1e3:.3f} g/cm^3 ({density_note}).",
        "",
        f"| casting | volume [cm^3] | mass [g] | mix [g] (+{MIX_MARGIN:.0%}) |",
        "|---|---|---|---|",
        row("1 airbag body (body mould + core lid + port pin)", body),
        row("2 strain-limiting base layer (tray)", base),
        row("finger", total),
        "",
        f"The finger solid (softgrip.plant.solid) holds {reference * 1e6:.2f} cm^3 of silicone; the casting is "
        f"{abs(total - reference) * 1e6:.3f} cm^3 ({abs(total / reference - 1) * 100:.2f} %) "
        f"{'less' if total < reference else 'more'}: the tube fills its {o.tube_od / MM:g} mm socket "
        f"({depth / MM:g} mm deep), and the {o.draft_deg:g} deg draft keeps each core's section at mid-depth.",
        "",
        "## Pour order",
        "",
        "1. Print the four parts (PLA or PETG). Resin prints can inhibit platinum-cure silicone: cure them fully or "
        "coat them. Spray mould release on every face the silicone touches.",
        "2. Body mould, floor down: push the port pin through the inlet wall until its head sits on the wall.",
        "3. Set the core lid on the body mould, cores down: its three keys fit the sockets one way only. Bolt it "
        f"with {len(mould.bolts)} M3 bolts.",
        f"4. Mix the body's silicone, degas it, pour it through the {mould.pour[2] / MM:g} mm pour hole over the tip "
        f"end until it rises in all {len(mould.vents)} vent holes.",
        "5. Cure (below). Pull the port pin, unbolt, lift the lid off: the cores leave through the open face. "
        "Peel the body out of the body mould.",
        f"6. Mix the base layer: pour its mass into the tray and level it ({g.bottom / MM:g} mm over "
        f"{g.length / MM:g} x {g.width / MM:g} mm).",
        "7. While the base layer is still wet, lay the body on it, open face down: the tray's guide wall lines it up. "
        "Cure, then take the finger out of the tray.",
        f"8. Glue the {o.tube_od / MM:g} mm tube into the socket at the inlet end with silicone adhesive.",
        "",
        "## Cure",
        "",
        "The seed names neither the silicone brand nor its cure schedule: mix ratio, pot life and cure time are the "
        "datasheet's. Pour each casting within its pot life; the base layer must still be wet in step 7. "
        "Warming speeds a platinum cure, but PLA softens from about 55 C: keep a PLA mould below 50 C.",
        "",
    ]
    return "\n".join(lines)
