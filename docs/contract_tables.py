"""The role contracts as reStructuredText tables, from tceas_ctrl.blocks.contract (for the docs)."""

from tceas_ctrl.blocks.contract import CONTRACTS, DIGITAL_CONTRACTS, SIGNAL_UNITS


def _signals(names):
    return ", ".join(f"``{n}`` ({SIGNAL_UNITS.get(n, '-')})" for n in names) or "none"


def _table(contracts, title):
    lines = [f".. list-table:: {title}", "   :header-rows: 1", "   :widths: 12 30 40 18", "",
             "   * - role", "     - what it does", "     - reads (any of)",
             "     - provides (must; may)"]
    for role, c in contracts.items():
        provides = _signals(c.required_outputs)
        if c.optional_outputs:
            provides += "; may: " + _signals(c.optional_outputs)
        reads = _signals(c.inputs)
        if c.required_inputs:
            reads += "; must read: " + ", ".join(f"``{n}``" for n in c.required_inputs)
        lines += [f"   * - {role}", f"     - {c.meaning}", f"     - {reads}",
                  f"     - {provides}"]
    return "\n".join(lines) + "\n"


def contracts_rst():
    """Both tables: the continuous loop's roles, and the digital diagram's."""
    return (_table(CONTRACTS, "The roles of closed_loop (continuous time)") + "\n"
            + _table(DIGITAL_CONTRACTS, "The digital diagram of sampled_loop (dt = Ts)"))
