"""Export the controller network of a scenario as an SSP 1.0 package (.ssp), with or without its plant.

The package holds the master FMU, the module-controller FMU(s), one parameter set (.ssv) per
component with the values the scenario implies, and SystemStructure.ssd with the connections
A–D between them. With a plant FMU (the scenario's own, or its arm exported by export_plant) the
package holds it too, wired to each module: τ to the plant, the sensors (q, q̇ from the encoder's
side, q_link from the link) back — the whole closed loop. What is left to the importing tool to
drive through the FMUs' own variables: the master's trajectory inputs and, without a plant, each
module's sensors and torque (libcosim reads only connections between components, and fmpy
expects every declared input connected).
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from fmpy import read_model_description

from controllers.description.robot import Robot
from controllers.settings import module_settings
from fmus.parameters import master_parameters, module_parameters

from orchestrator.cosim.network import KINDS
from orchestrator.fmi import ports
from orchestrator.fmi.fmu_cache import fmu_paths
from orchestrator.fmi.portmap import port_table, resolve
from orchestrator.log.outputs import ZIP, output
from orchestrator.scenario.model import Scenario, desired

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
ET.register_namespace("ssd", SSD)
ET.register_namespace("ssc", SSC)
ET.register_namespace("ssv", SSV)


def _q(ns, tag):
    return f"{{{ns}}}{tag}"


def _parameter_set(name: str, values: dict[str, float], types: dict[str, str]) -> bytes:
    """The values as the FMU's types have them (an Integer parameter as a whole number)."""
    root = ET.Element(_q(SSV, "ParameterSet"), {"version": "1.0", "name": name})
    params = ET.SubElement(root, _q(SSV, "Parameters"))
    for key, value in values.items():
        p = ET.SubElement(params, _q(SSV, "Parameter"), {"name": key})
        integer = types[key] == "Integer"
        ET.SubElement(p, _q(SSV, types[key]), {"value": str(int(value)) if integer else repr(float(value))})
    return ET.tostring(root, xml_declaration=True, encoding="UTF-8")


def _types(fmu: Path) -> dict[str, str]:
    """The SSP connector type of each of an FMU's variables: Real (FMI 2 Real, FMI 3 Float64/32) or
    Integer (FMI 2 Integer, FMI 3 Int*/UInt*)."""
    return {v.name: "Real" if v.type in ("Real", "Float64", "Float32") else "Integer"
            for v in read_model_description(str(fmu)).modelVariables}


def _component(parent, name: str, source: str, connectors: list[tuple[str, str]], ssv: str, types: dict[str, str]):
    comp = ET.SubElement(parent, _q(SSD, "Component"), {"name": name, "type": "application/x-fmu-sharedlibrary",
                                                        "source": source})
    cons = ET.SubElement(comp, _q(SSD, "Connectors"))
    for cname, kind in connectors:
        c = ET.SubElement(cons, _q(SSD, "Connector"), {"name": cname, "kind": kind})
        ET.SubElement(c, _q(SSC, types[cname]))  # the FMU variable's own type: importers check they agree
    binds = ET.SubElement(comp, _q(SSD, "ParameterBindings"))
    ET.SubElement(binds, _q(SSD, "ParameterBinding"), {"source": ssv})
    return comp


def _connect(parent, start, start_connector, end, end_connector):
    ET.SubElement(parent, _q(SSD, "Connection"), {"startElement": start, "startConnector": start_connector,
                                                  "endElement": end, "endConnector": end_connector})


def _plant(elements, connections, sc: Scenario, n: int, plant: Path, files: dict, module_ports: list[dict]) -> None:
    """The plant component and its wires to the modules (module_ports: each module's port → variable)."""
    spec = sc.plant.fmu
    names = (resolve(str(plant), f"{sc.plant.variant} plant", n, spec.mapping)[0] if spec
             else {p: p for p in port_table(f"{sc.plant.variant} plant", n)})
    source = f"resources/{plant.name}"
    files[source] = plant
    motor = sc.plant.encoder.side == "motor"
    wires = []  # (plant variable, its kind, module k, the module's port)
    for k in range(1, n + 1):
        wires.append((names[f"tau[{k}]"], "input", k, ports.TORQUE))
        for sensor, ours in zip(ports.SENSORS, (f"theta[{k}]" if motor else f"q[{k}]",
                                                f"theta_dot[{k}]" if motor else f"qdot[{k}]", f"q[{k}]")):
            wires.append((names[ours], "output", k, sensor))
    wires = [w for w in wires if module_ports[w[2] - 1].get(w[3])]
    types = _types(plant)
    values = dict(spec.parameters) if spec else {}
    files["resources/plant.ssv"] = _parameter_set("plant", values, types)
    _component(elements, "plant", source, list(dict.fromkeys((v, kind) for v, kind, _, _ in wires)),
               "resources/plant.ssv", types)
    for variable, kind, k, port in wires:
        theirs = module_ports[k - 1][port]
        if kind == "input":
            _connect(connections, f"module{k}", theirs, "plant", variable)
        else:
            _connect(connections, "plant", variable, f"module{k}", theirs)


def export_ssp(sc: Scenario, robot: Robot, out: str | Path, fmu_dir=None, plant: Path | None = None) -> Path:
    """The package at out; plant: the plant FMU it holds and wires to the modules (None: without one)."""
    n = robot.n
    paths = fmu_paths(sc, n, fmu_dir)
    settings = module_settings(sc.controller, robot, sc.T, q0=desired(sc, n)(0.0)[0])
    out = Path(out)
    root = ET.Element(_q(SSD, "SystemStructureDescription"), {"version": "1.0", "name": sc.name,
                                                              "description": sc.description or sc.name})
    system = ET.SubElement(root, _q(SSD, "System"), {"name": "closed_loop" if plant else "controller_network"})
    elements = ET.SubElement(system, _q(SSD, "Elements"))
    connections = ET.SubElement(system, _q(SSD, "Connections"))
    spec_m = sc.fmus.master_spec
    name_m = (resolve(spec_m.path, "master", n, spec_m.mapping)[0] if spec_m
              else {port: port for port in port_table("master", n)})
    master_source = f"resources/{Path(paths['master']).name}"
    files: dict[str, bytes | Path] = {master_source: paths["master"]}
    master_cons = []  # only connected connectors: importers (fmpy) expect every declared input wired
    module_ports = []
    for k in range(1, n + 1):
        master_cons += [(name_m[v], "input") for kind in "AC" for v in ports.master_names(kind, k)]
        master_cons += [(name_m[v], "output") for kind in "BD" for v in ports.master_names(kind, k)]
    types_m = _types(paths["master"])
    files["resources/master.ssv"] = _parameter_set(
        "master", dict(spec_m.parameters) if spec_m else master_parameters(robot, sc.controller.lambda_), types_m)
    _component(elements, "master", master_source, master_cons, "resources/master.ssv", types_m)
    for k, s in enumerate(settings, start=1):
        name = f"module{k}"
        source, file, resolved, values = _module(sc, n, k, paths["module"], s)
        files[source] = file
        types = _types(files[source])
        files[f"resources/{name}.ssv"] = _parameter_set(name, values, types)
        own = {"input": ports.module_names("B") + ports.module_names("D"),
               "output": ports.module_names("A") + ports.module_names("C")}
        if plant:
            own["input"] = own["input"] + ports.SENSORS
            own["output"] = own["output"] + [ports.TORQUE]
        module_ports.append(resolved)
        cons = [(resolved[p], kind) for kind, names in own.items() for p in names if resolved.get(p)]
        _component(elements, name, source, cons, f"resources/{name}.ssv", types)
        for kind in KINDS:  # A and C up to the master, B and D down to the module
            for ours, theirs in zip(ports.module_names(kind), ports.master_names(kind, k)):
                if not resolved.get(ours):
                    continue
                if kind in "AC":
                    _connect(connections, name, resolved[ours], "master", name_m[theirs])
                else:
                    _connect(connections, "master", name_m[theirs], name, resolved[ours])
    if plant:
        _plant(elements, connections, sc, n, Path(plant), files, module_ports)
    ET.SubElement(root, _q(SSD, "DefaultExperiment"), {"startTime": "0", "stopTime": repr(sc.duration)})
    ET.indent(root)
    files["SystemStructure.ssd"] = ET.tostring(root, xml_declaration=True, encoding="UTF-8")
    with output(out, ZIP) as target:
        with zipfile.ZipFile(target.partial, "w", zipfile.ZIP_DEFLATED) as z:
            for name, content in files.items():
                z.writestr(name, content if isinstance(content, bytes) else Path(content).read_bytes())
        target.commit()
    return out


def _module(sc: Scenario, n: int, k: int, own: Path, settings) -> tuple[str, Path, dict, dict]:
    """Module k's component: its source in the package, its file, its ports' variables, its parameters
    (a foreign controller's own, or vdcsim's module FMU's from the settings)."""
    spec = sc.fmus.modules.get(k)
    if spec:
        return (f"resources/{Path(spec.path).name}", Path(spec.path), resolve(spec.path, "module", n, spec.mapping)[0],
                dict(spec.parameters))
    every = ports.SENSORS + [ports.TORQUE] + sum((ports.module_names(x) for x in KINDS), [])
    return "resources/vdc_module.fmu", own, {p: p for p in every}, module_parameters(settings)
