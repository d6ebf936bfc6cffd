"""SSP 1.0 export of a subject's calibrated liver (System Structure and Parameterization).

``export_liver(path, values, name=...)`` writes a zip archive ``<id>.ssp`` holding

    SystemStructure.ssd                  one system with one component, the liver FMU
    resources/Cosim_Organs_Liver.fmu     the shipped FMU (FMI 2.0, co-simulation), unchanged
    resources/<id>.ssv                   the subject's parameter set "calibrated" (SI units,
                                         with <ssv:Units>)

The component ``liver`` has the FMU's inputs ``P_a``, ``P_pv``, ``P_v`` [Pa] and its outputs
``Q_a``, ``Q_pv``, ``Q_v`` [m^3/s], ``P_t_1..3`` [Pa] as connectors, and one parameter binding,
the ``.ssv``: resistances ``R_ha``, ``R_pv``, ``R_l`` [Pa s/m^3], compliance per unit mass
``C_l`` [m^3/(Pa kg)], lobe masses ``M``, ``M_1..3`` [kg], initial lobe pressures
``P_t_i_0 = P_t`` [Pa], and the inputs' start values. The FMU integrates, per lobe i,
``C_l M_i dP_t,i/dt = Q_a,i + Q_pv,i - Q_v,i`` with ``Q_a,i = (P_a - P_t,i) M_i / (R_ha M)``
and the like (``docs/organ-models.md``).

What each importer needs, read in its SSP reader (and tested in ``tests/clinical/test_ssp.py``):

* the SSP 1.0 schema: the ``.ssd`` and ``.ssv`` validate against the standard's XSD;
* **libcosim** (libcosimpy) applies a component's first parameter binding by default; its step
  comes from the ``com.opensimulationplatform`` annotation of ``DefaultExperiment``
  (``osp:FixedStepAlgorithm baseStepSize``);
* **OMSimulator** refuses a system without its ``org.openmodelica`` annotation (the system's
  type, here a weakly coupled system with the fixed-step master ``oms-ma`` and the same step),
  model and system names that are not identifiers (``[a-zA-Z][a-zA-Z0-9_-]*``), and any other
  child of the root, the system or the component than those it knows: the archive has exactly
  those; it applies the binding by default;
* **Ecos** turns each binding into a *named* parameter set and applies one only when it is
  named at initialisation, whatever the archive says: ``sim.init(parameter_set="calibrated")``
  (:data:`SET_NAME`, the same in every archive); it takes the step as an argument.

Each vendor annotation is ignored by the other tools (SSP 1.0 allows them: ``ssc:Annotation``
of any type).
"""
from __future__ import annotations

import io
import re
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .liver import fmu_path
from .runner import atomic_write

SET_NAME = "calibrated"
STEP = 1e-3                # [s] the communication step the annotations give the importers
OMS_NS = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"
OSP_NS = "http://opensimulationplatform.com/SSP/OSPAnnotations"
SSD_NS = ('xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription" '
          'xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" '
          'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"')
INPUTS = ("P_a", "P_pv", "P_v")
OUTPUTS = ("Q_a", "Q_pv", "Q_v", "P_t_1", "P_t_2", "P_t_3")
SETTING = ("R_ha", "R_pv", "R_l", "P_t", "P_a", "P_pv", "P_v")
UNITS = {"Pa": (1, -1, -2), "m3/s": (0, 3, -1), "Pa.s/m3": (1, -4, -1),
         "m3/(Pa.kg)": (-2, 4, 2), "kg": (1, 0, 0)}     # (kg, m, s) exponents
_NOT_IDENT = re.compile(r"[^A-Za-z0-9_-]")


def identifier(name: str) -> str:
    """``name`` as an SSP/OMSimulator identifier ``[a-zA-Z][a-zA-Z0-9_-]*``: other characters
    become ``_``, and a name that does not start with a letter gets the prefix ``S_``."""
    s = _NOT_IDENT.sub("_", name)
    return s if s[:1].isalpha() and s[:1].isascii() else "S_" + s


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


def ssd_text(name: str, ssv_source: str, fmu_name: str, stop_time: float,
             step: float = STEP) -> str:
    """The ``.ssd``: ``name`` is an :func:`identifier`; ``ssv_source`` the binding's path."""
    conns = [f'          <ssd:Connector name="{n}" kind="input"><ssc:Real unit="{_unit(n)}"/>'
             "</ssd:Connector>" for n in INPUTS]
    conns += [f'          <ssd:Connector name="{n}" kind="output"><ssc:Real unit="{_unit(n)}"/>'
              "</ssd:Connector>" for n in OUTPUTS]
    return f'''<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name={quoteattr(name)} generationTool="cosim" {SSD_NS}
    xmlns:oms="{OMS_NS}" xmlns:osp="{OSP_NS}">
  <ssd:System name="liver_system" description="cosim: a subject's calibrated three-lobe liver">
    <ssd:Elements>
      <ssd:Component name="liver" type="application/x-fmu-sharedlibrary" source="resources/{fmu_name}">
        <ssd:Connectors>
{chr(10).join(conns)}
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding type="application/x-ssp-parameter-set" source={quoteattr(ssv_source)}/>
        </ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
    <ssd:Annotations>
      <ssc:Annotation type="org.openmodelica">
        <oms:Annotations>
          <oms:SimulationInformation>
            <oms:FixedStepMaster description="oms-ma" stepSize="{step!r}" absoluteTolerance="1e-06" relativeTolerance="1e-06"/>
          </oms:SimulationInformation>
        </oms:Annotations>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:System>
{_units_xml("ssd", INPUTS + OUTPUTS)}
  <ssd:DefaultExperiment startTime="0.0" stopTime="{float(stop_time)!r}">
    <ssd:Annotations>
      <ssc:Annotation type="com.opensimulationplatform">
        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize="{step!r}"/></osp:Algorithm>
      </ssc:Annotation>
    </ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
'''


def values_from_setting(setting: dict, set_params: dict) -> dict:
    """The parameter set of the archive from the setting the liver FMU was run with (the
    :data:`SETTING` keys, SI): the named liver set's compliance and masses (``set_params``),
    the resistances, ``P_t,i(0) = P_t``, and the inputs' start values."""
    missing = [k for k in SETTING if k not in setting]
    if missing:
        raise KeyError(", ".join(missing))
    values = dict(set_params)
    values.update({k: float(setting[k]) for k in ("R_ha", "R_pv", "R_l")})
    for i in (1, 2, 3):
        values[f"P_t_{i}_0"] = float(setting["P_t"])
    values.update({k: float(setting[k]) for k in INPUTS})
    return values


def liver_values(record_chain: dict, cfg, set_name_params: dict) -> dict:
    """The parameter set of a calibrated paper chain (its resistances, ``P_t``, ``P_a``; the
    configuration's ``P_pv`` and ``P_v``)."""
    setting = {k: record_chain[k] for k in ("R_ha", "R_pv", "R_l", "P_t", "P_a")}
    setting.update(P_pv=cfg.P_pv, P_v=cfg.P_v)
    return values_from_setting(setting, set_name_params)


def export_liver(path: Path, values: dict, *, name: str, stop_time: float = 10.0,
                 step: float = STEP, fmu: Path | None = None) -> Path:
    """Write the SSP archive (atomically). ``values`` are FMU variable names -> SI values;
    ``name`` (the subject id) names the archive's model, as an :func:`identifier`."""
    if not step > 0:
        raise ValueError(f"step {step!r} s: must be > 0")
    fmu = Path(fmu or fmu_path())
    ident = identifier(name)
    ssv = f"resources/{ident}.ssv"
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("SystemStructure.ssd", ssd_text(ident, ssv, fmu.name, stop_time, step))
        z.writestr(ssv, ssv_text(SET_NAME, values))
        z.write(fmu, f"resources/{fmu.name}")
    atomic_write(Path(path), buf.getvalue())
    return Path(path)
