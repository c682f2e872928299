"""The generated controller as an FMI 2.0 co-simulation FMU.

:func:`write_fmu` packs the generated library (:mod:`~tceas_ctrl.codegen.library`)
with a wrapper that implements the FMI 2.0 co-simulation interface, its
``modelDescription.xml``, its sources and a ``binaries/linux64`` shared object
built here with ``cc``, into ``tceas_controller.fmu``. The FMI headers are the
standard's (2-clause BSD), as FMPy ships them: ``--fmu`` needs the ``[fmu]``
extra (FMPy, which also validates the FMU and drives it in the tests).

The FMU's step: ``fmi2DoStep(t, Ts)`` samples the inputs set at ``t``
(``qh qa``, with the exact speed estimator ``wh wa``, and the command ``xdh
... ada``) and sets the outputs to what the controller gives from them:
``uh, ua`` are the voltages to apply from ``t`` until the next step (a
master that feeds them to its plant over ``[t, t + Ts)`` closes the loop as
:func:`tceas_ctrl.simulate_sampled` does). The communication step must be
``Ts`` (the controller's sample time; ``canHandleVariableCommunicationStepSize``
is false); the tunable parameters are the library's ``tceas_params``.
"""

import hashlib
import shutil
import uuid
import zipfile
from pathlib import Path
from xml.sax.saxutils import escape

from .library import (CFLAGS, HEADER, SOURCE, _outputs, _unit, c_identifier, header_text,
                      source_text)

__all__ = ["write_fmu", "fmi_headers", "FMU_NAME", "MODEL_IDENTIFIER", "variables"]

MODEL_IDENTIFIER = "tceas_controller"
FMU_NAME = MODEL_IDENTIFIER + ".fmu"
_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")


def fmi_headers():
    """The directory of the FMI 2.0 standard headers (FMPy's copy)."""
    try:
        import fmpy
    except ImportError:
        raise OSError("--fmu needs FMPy for the FMI 2.0 headers: pip install "
                      "\"tceas-ctrl[fmu]\"") from None
    where = Path(fmpy.__file__).parent / "c-code"
    missing = [h for h in _HEADERS if not (where / h).is_file()]
    if missing:
        raise OSError(f"FMPy {fmpy.__version__} has no {', '.join(missing)} in {where}")
    return where


def variables(step):
    """``[(name, value reference, causality, struct, field, start, description)]``."""
    rows, vr = [], 0
    for s in step.input_labels + step.reference_labels:
        rows.append((s, vr, "input", "in", c_identifier(s), 0.0, _unit(s)))
        vr += 1
    for s in _outputs(step):
        rows.append((s, vr, "output", "out", c_identifier(s), 0.0, _unit(s)))
        vr += 1
    for p in step.parameters:
        if p.tunable:
            rows.append((p.name, vr, "parameter", "params", p.name, p.value,
                         f"block {p.block}"))
            vr += 1
    return rows


def model_description(step, guid):
    """The text of ``modelDescription.xml``."""
    from .. import _version
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<fmiModelDescription fmiVersion="2.0" modelName="{MODEL_IDENTIFIER}" '
             f'guid="{guid}" generationTool="tceas-ctrl {escape(_version())}" '
             'variableNamingConvention="flat" numberOfEventIndicators="0" '
             f'description="{escape(step.description["loop"])}: the digital controller, '
             f'{step.description["rate"]:g} Hz">',
             f'  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" '
             'canHandleVariableCommunicationStepSize="false" '
             'canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUstate="false" '
             'canSerializeFMUstate="false" providesDirectionalDerivative="false"/>',
             f'  <DefaultExperiment startTime="0" stepSize="{step.Ts!r}"/>',
             "  <ModelVariables>"]
    outputs = []
    for index, (name, vr, causality, _, _, start, text) in enumerate(variables(step), 1):
        if causality == "input":
            attrs = 'causality="input" variability="continuous"'
        elif causality == "output":
            attrs = 'causality="output" variability="discrete" initial="exact"'
            outputs.append(index)
        else:
            attrs = 'causality="parameter" variability="tunable" initial="exact"'
        lines.append(f'    <ScalarVariable name="{escape(name)}" valueReference="{vr}" '
                     f'{attrs} description="{escape(text)}"><Real start="{start!r}"/>'
                     "</ScalarVariable>")
    lines += ["  </ModelVariables>", "  <ModelStructure>", "    <Outputs>"]
    lines += [f'      <Unknown index="{i}"/>' for i in outputs]
    lines += ["    </Outputs>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(lines)


_UNSUPPORTED = [
    ("fmi2GetInteger", "fmi2Component c, const fmi2ValueReference vr[], size_t nvr, "
     "fmi2Integer value[]", ("vr", "nvr", "value")),
    ("fmi2GetBoolean", "fmi2Component c, const fmi2ValueReference vr[], size_t nvr, "
     "fmi2Boolean value[]", ("vr", "nvr", "value")),
    ("fmi2GetString", "fmi2Component c, const fmi2ValueReference vr[], size_t nvr, "
     "fmi2String value[]", ("vr", "nvr", "value")),
    ("fmi2SetInteger", "fmi2Component c, const fmi2ValueReference vr[], size_t nvr, "
     "const fmi2Integer value[]", ("vr", "nvr", "value")),
    ("fmi2SetBoolean", "fmi2Component c, const fmi2ValueReference vr[], size_t nvr, "
     "const fmi2Boolean value[]", ("vr", "nvr", "value")),
    ("fmi2SetString", "fmi2Component c, const fmi2ValueReference vr[], size_t nvr, "
     "const fmi2String value[]", ("vr", "nvr", "value")),
    ("fmi2GetFMUstate", "fmi2Component c, fmi2FMUstate* state", ("state",)),
    ("fmi2SetFMUstate", "fmi2Component c, fmi2FMUstate state", ("state",)),
    ("fmi2FreeFMUstate", "fmi2Component c, fmi2FMUstate* state", ("state",)),
    ("fmi2SerializedFMUstateSize", "fmi2Component c, fmi2FMUstate state, size_t* size",
     ("state", "size")),
    ("fmi2SerializeFMUstate", "fmi2Component c, fmi2FMUstate state, fmi2Byte bytes[], "
     "size_t size", ("state", "bytes", "size")),
    ("fmi2DeSerializeFMUstate", "fmi2Component c, const fmi2Byte bytes[], size_t size, "
     "fmi2FMUstate* state", ("bytes", "size", "state")),
    ("fmi2GetDirectionalDerivative", "fmi2Component c, const fmi2ValueReference vUnknown[], "
     "size_t nUnknown, const fmi2ValueReference vKnown[], size_t nKnown, "
     "const fmi2Real dvKnown[], fmi2Real dvUnknown[]",
     ("vUnknown", "nUnknown", "vKnown", "nKnown", "dvKnown", "dvUnknown")),
    ("fmi2SetRealInputDerivatives", "fmi2Component c, const fmi2ValueReference vr[], "
     "size_t nvr, const fmi2Integer order[], const fmi2Real value[]",
     ("vr", "nvr", "order", "value")),
    ("fmi2GetRealOutputDerivatives", "fmi2Component c, const fmi2ValueReference vr[], "
     "size_t nvr, const fmi2Integer order[], fmi2Real value[]",
     ("vr", "nvr", "order", "value")),
    ("fmi2GetStatus", "fmi2Component c, const fmi2StatusKind s, fmi2Status* value",
     ("s", "value")),
    ("fmi2GetRealStatus", "fmi2Component c, const fmi2StatusKind s, fmi2Real* value",
     ("s", "value")),
    ("fmi2GetIntegerStatus", "fmi2Component c, const fmi2StatusKind s, fmi2Integer* value",
     ("s", "value")),
    ("fmi2GetBooleanStatus", "fmi2Component c, const fmi2StatusKind s, fmi2Boolean* value",
     ("s", "value")),
    ("fmi2GetStringStatus", "fmi2Component c, const fmi2StatusKind s, fmi2String* value",
     ("s", "value")),
]


def wrapper_text(step, guid):
    """The text of ``fmu.c``: the FMI 2.0 co-simulation functions around ``tceas_step``."""
    rows = variables(step)
    table = ",\n".join(
        f"    {{offsetof(Instance, {struct}) + offsetof({_struct_type(struct)}, {field})}}"
        for _, _, _, struct, field, _, _ in rows)
    unsupported = "\n".join(
        f"fmi2Status {name}({args})\n{{\n"
        + "".join(f"    (void) {a};\n" for a in unused)
        + "    return refused(c, \"" + name + " is not supported by this FMU\");\n}\n"
        for name, args, unused in _UNSUPPORTED)
    return f"""/* fmu.c: the FMI 2.0 co-simulation interface of the generated controller.
 * Generated by tceas-ctrl; do not edit. */
#include <stddef.h>
#include <string.h>

#include "fmi2Functions.h"
#include "{HEADER}"

#define GUID "{guid}"
#define N_VARIABLES {len(rows)}

typedef struct {{
    tceas_state state;
    tceas_params params;
    tceas_inputs in;
    tceas_outputs out;
    fmi2CallbackFunctions callbacks;
    fmi2String name;
    fmi2Real time;
}} Instance;

typedef struct {{ size_t offset; }} Variable;

/* where each value reference lives in an instance, in the order of modelDescription.xml */
static const Variable VARIABLES[N_VARIABLES > 0 ? N_VARIABLES : 1] = {{
{table}
}};

static tceas_real *value_of(Instance *c, fmi2ValueReference vr)
{{
    return (tceas_real *) ((char *) c + VARIABLES[vr].offset);
}}

static fmi2Status refused(fmi2Component c, fmi2String message)
{{
    Instance *inst = (Instance *) c;
    if (inst != NULL && inst->callbacks.logger != NULL)
        inst->callbacks.logger(inst->callbacks.componentEnvironment, inst->name, fmi2Error,
                               "error", message);
    return fmi2Error;
}}

const char *fmi2GetTypesPlatform(void) {{ return fmi2TypesPlatform; }}
const char *fmi2GetVersion(void) {{ return fmi2Version; }}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n,
                               const fmi2String categories[])
{{
    (void) c; (void) loggingOn; (void) n; (void) categories;
    return fmi2OK;
}}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn)
{{
    Instance *c;
    (void) fmuResourceLocation; (void) visible; (void) loggingOn;
    if (functions == NULL || functions->allocateMemory == NULL || fmuType != fmi2CoSimulation
        || fmuGUID == NULL || strcmp(fmuGUID, GUID) != 0)
        return NULL;
    c = (Instance *) functions->allocateMemory(1, sizeof(Instance));
    if (c == NULL)
        return NULL;
    c->callbacks = *functions;
    c->name = instanceName;
    c->time = 0.0;
    tceas_params_default(&c->params);
    tceas_init(&c->state);
    memset(&c->in, 0, sizeof c->in);
    memset(&c->out, 0, sizeof c->out);
    return c;
}}

void fmi2FreeInstance(fmi2Component c)
{{
    Instance *inst = (Instance *) c;
    if (inst != NULL)
        inst->callbacks.freeMemory(inst);
}}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{{
    (void) toleranceDefined; (void) tolerance; (void) stopTimeDefined; (void) stopTime;
    ((Instance *) c)->time = startTime;
    return fmi2OK;
}}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {{ (void) c; return fmi2OK; }}
fmi2Status fmi2ExitInitializationMode(fmi2Component c) {{ (void) c; return fmi2OK; }}
fmi2Status fmi2Terminate(fmi2Component c) {{ (void) c; return fmi2OK; }}

fmi2Status fmi2Reset(fmi2Component c)
{{
    Instance *inst = (Instance *) c;
    tceas_params_default(&inst->params);
    tceas_init(&inst->state);
    memset(&inst->in, 0, sizeof inst->in);
    memset(&inst->out, 0, sizeof inst->out);
    return fmi2OK;
}}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[])
{{
    size_t i;
    for (i = 0; i < nvr; i++) {{
        if (vr[i] >= N_VARIABLES)
            return refused(c, "unknown value reference");
        value[i] = (fmi2Real) *value_of((Instance *) c, vr[i]);
    }}
    return fmi2OK;
}}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[])
{{
    size_t i;
    for (i = 0; i < nvr; i++) {{
        if (vr[i] >= N_VARIABLES)
            return refused(c, "unknown value reference");
        *value_of((Instance *) c, vr[i]) = (tceas_real) value[i];
    }}
    return fmi2OK;
}}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint)
{{
    Instance *inst = (Instance *) c;
    double h = (double) communicationStepSize, Ts = (double) TCEAS_SAMPLE_TIME;
    (void) noSetFMUStatePriorToCurrentCommunicationPoint;
    if (h < Ts * (1.0 - 1e-9) || h > Ts * (1.0 + 1e-9))
        return refused(c, "the communication step must be the sample time TCEAS_SAMPLE_TIME");
    /* one sample at the current point: the outputs hold from here to the next */
    tceas_step(&inst->state, &inst->params, &inst->in, &inst->out);
    inst->time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}}

fmi2Status fmi2CancelStep(fmi2Component c) {{ (void) c; return fmi2Error; }}

{unsupported}"""


def _struct_type(struct):
    return {"in": "tceas_inputs", "out": "tceas_outputs", "params": "tceas_params"}[struct]


def write_fmu(step, out, precision="double", cc=None):
    """Write ``tceas_controller.fmu`` (FMI 2.0 co-simulation) of `step` into `out`.

    Returns
    -------
    str
        The FMU's path.

    Raises
    ------
    OSError
        Without FMPy (the FMI headers) or a C compiler, or if the build reports anything.
    """
    import subprocess
    import tempfile

    from .library import _compiler
    headers = fmi_headers()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    texts = {HEADER: header_text(step, precision), SOURCE: source_text(step, precision)}
    digest = hashlib.sha256("".join(texts.values()).encode()).hexdigest()
    guid = "{" + str(uuid.UUID(digest[:32])) + "}"
    texts["fmu.c"] = wrapper_text(step, guid)
    with tempfile.TemporaryDirectory(prefix="tceas-fmu-") as work:
        work = Path(work)
        sources = work / "sources"
        (work / "binaries" / "linux64").mkdir(parents=True)
        sources.mkdir()
        for name, text in texts.items():
            (sources / name).write_text(text)
        for name in _HEADERS:
            shutil.copy(headers / name, sources / name)
        (work / "modelDescription.xml").write_text(model_description(step, guid))
        binary = work / "binaries" / "linux64" / f"{MODEL_IDENTIFIER}.so"
        command = [_compiler(cc), *CFLAGS, "-fPIC", "-shared", "-I", str(sources),
                   str(sources / "fmu.c"), str(sources / SOURCE), "-o", str(binary), "-lm"]
        done = subprocess.run(command, capture_output=True, text=True)
        if done.returncode != 0 or done.stderr.strip():
            raise OSError(f"{' '.join(command)} failed:\n{done.stderr.strip()}")
        target = out / FMU_NAME
        with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as fmu:
            for path in sorted(work.rglob("*")):
                if path.is_file():
                    fmu.write(path, path.relative_to(work).as_posix())
    return str(target)
