"""SSP 1.0 export of a subject's calibrated liver (System Structure and Parameterization).

``export_liver(path, parameters, ...)`` writes a zip archive ``<name>.ssp`` holding

    SystemStructure.ssd                  one system with one component, the liver FMU
    resources/Cosim_Organs_Liver.fmu     the shipped FMU (FMI 2.0, co-simulation), unchanged
    resources/<set>.ssv                  the subject's parameter set (SI units, with <ssv:Units>)

The component's connectors are the FMU's inputs ``P_a``, ``P_pv``, ``P_v`` and its flow and
pressure outputs; the parameter binding applies the ``.ssv`` (resistances ``R_ha``, ``R_pv``,
``R_l``, compliance ``C_l``, masses, initial lobe pressures, and the portal and hepatic-vein
pressures as input start values). Any SSP 1.0 importer (tested: Ecos through ecospy) loads the
archive, applies the set and runs the liver.
"""
from __future__ import annotations

import io
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .liver import fmu_path
from .runner import atomic_write

SSD_NS = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
          'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
          'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"')
INPUTS = ("P_a", "P_pv", "P_v")
OUTPUTS = ("Q_a", "Q_pv", "Q_v", "P_t_1", "P_t_2", "P_t_3")
UNITS = {"Pa": (1, -1, -2), "m3/s": (0, 3, -1), "Pa.s/m3": (1, -4, -1),
         "m3/(Pa.kg)": (-2, 4, 2), "kg": (1, 0, 0)}     # (kg, m, s) exponents


def _unit(name: str) -> str | None:
    if name.startswith(("R_",)):
        return "Pa.s/m3"
    if name.startswith(("P_",)):
        return "Pa"
    if name.startswith("Q_"):
        return "m3/s"
    if name == "C_l":
        return "m3/(Pa.kg)"
    if name.startswith("M"):
        return "kg"
    return None


def _units_xml(ns: str, names) -> str:
    used = sorted({_unit(n) for n in names if _unit(n)})
    out = [f"  <{ns}:Units>"]
    for u in used:
        kg, m, s = UNITS[u]
        out.append(f'    <ssc:Unit name="{u}"><ssc:BaseUnit kg="{kg}" m="{m}" s="{s}"/></ssc:Unit>')
    out.append(f"  </{ns}:Units>")
    return "\n".join(out)


def ssv_text(set_name: str, values: dict) -> str:
    rows = []
    for k, v in values.items():
        u = _unit(k)
        unit = f" unit={quoteattr(u)}" if u else ""
        rows.append(f'    <ssv:Parameter name={quoteattr(k)}><ssv:Real value="{float(v)!r}"'
                    f"{unit}/></ssv:Parameter>")
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<ssv:ParameterSet version="1.0" '
            f'name={quoteattr(set_name)} {SSD_NS}>\n  <ssv:Parameters>\n' + "\n".join(rows) +
            "\n  </ssv:Parameters>\n" + _units_xml("ssv", values) + "\n</ssv:ParameterSet>\n")


def ssd_text(name: str, set_name: str, fmu_name: str, stop_time: float) -> str:
    conns = [f'        <ssd:Connector name="{n}" kind="input"><ssc:Real unit="{_unit(n)}"/>'
             "</ssd:Connector>" for n in INPUTS]
    conns += [f'        <ssd:Connector name="{n}" kind="output"><ssc:Real unit="{_unit(n)}"/>'
              "</ssd:Connector>" for n in OUTPUTS]
    return f'''<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name={quoteattr(name)} {SSD_NS}>
  <ssd:System name={quoteattr(name)} description="cosim: a subject's calibrated three-lobe liver (Wu et al., Algorithm 2)">
    <ssd:Elements>
      <ssd:Component name="liver" type="application/x-fmu-sharedlibrary" source="resources/{fmu_name}">
        <ssd:Connectors>
{chr(10).join(conns)}
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding type="application/x-ssp-parameter-set" source="resources/{set_name}.ssv"/>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
{_units_xml("ssd", INPUTS + OUTPUTS)}
  <ssd:DefaultExperiment startTime="0" stopTime="{stop_time!r}"/>
</ssd:SystemStructureDescription>
'''


def liver_values(record_chain: dict, cfg, set_name_params: dict) -> dict:
    """The parameter set of a calibrated chain: the liver set's compliance and masses, the
    subject's resistances, ``P_t,i(0) = P_t``, and the input start values."""
    values = dict(set_name_params)
    values.update({"R_ha": record_chain["R_ha"], "R_pv": record_chain["R_pv"],
                   "R_l": record_chain["R_l"]})
    for i in (1, 2, 3):
        values[f"P_t_{i}_0"] = record_chain["P_t"]
    values.update({"P_a": record_chain["P_a"], "P_pv": cfg.P_pv, "P_v": cfg.P_v})
    return values


def export_liver(path: Path, values: dict, *, name: str, stop_time: float = 10.0,
                 fmu: Path | None = None) -> Path:
    """Write the SSP archive (atomically). ``values`` are FMU variable names -> SI values."""
    fmu = Path(fmu or fmu_path())
    set_name = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd_text(set_name, set_name, fmu.name, stop_time))
        z.writestr(f"resources/{set_name}.ssv", ssv_text(set_name, values))
        z.write(fmu, f"resources/{fmu.name}")
    atomic_write(Path(path), buf.getvalue())
    return Path(path)
