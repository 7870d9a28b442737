"""Generate C for a model: model file -> validated model -> CasADi functions -> manifest -> C.

Everything is written to a temporary folder first and swapped into ``generated/<model>/`` as a
whole when complete (:mod:`codegen.emit.atomic`), under a lock, so a failed, killed or concurrent
run leaves the previous output whole.  Nothing written depends on the time or on where the
repository is: the same inputs give byte-identical files, and a run that would write the same
bytes leaves the files alone (it only touches the manifest, Make's stamp).

Two digests tie the files to what made them: the input hash (the model file, the URDF and the
tool versions: what the user changes; a URDF derived from the vendor's, with a mount or locked
joints, is a function of those two files and is written beside the C as ``<model>.urdf``) and
the code digest (the generated C and its header:
what the generator made of them). A change of the generator's sources that does not change the C
changes neither.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import re
import shutil
import tempfile
from pathlib import Path

import casadi as ca
import pinocchio as pin

from .. import __version__
from ..contract import MAX_STEPS, PARAMETER_RANGES, c_macros, input_layout, output_layout
from ..derive import derive_model
from ..derive.control import __doc__ as CONTROL_CONVENTIONS
from ..derive.symbolic import __doc__ as CONVENTIONS
from ..errors import ModelError
from ..model import load_model
from ..paths import generated_dir, library_path, relative
from .atomic import exclusive, recover_tree, replace_tree, same_tree
from .compiled import load_manifest
from .derived import cache_folder, save_functions

#: CasADi's code-generation options (the benchmark's plain code generation uses the same).
CODEGEN_OPTIONS = {"with_header": True}


def input_hash(model):
    """SHA-256 of the model's own inputs: what a user changes to get other code.

    Parameters
    ----------
    model : RobotModel

    Returns
    -------
    str
        ``"sha256:<hex>"`` over the model file and the URDF (names and bytes) and the CasADi,
        Pinocchio and codegen versions.  The runtime's SIL executable carries it
        (``FBM_INPUT_HASH``), so a build older than its model file is refused.
    """
    h = hashlib.sha256()
    for path in (model.model_file, model.urdf):
        h.update(relative(path).encode() + b"\0" + Path(path).read_bytes() + b"\0")
    h.update(f"casadi {ca.__version__} pinocchio {pin.__version__} codegen {__version__}".encode())
    return "sha256:" + h.hexdigest()


def code_digest(source, header):
    """SHA-256 of the generated C and its header (the text, banner included): what the
    generator made; written into ``<model>_model.h`` (``FBM_CODE_DIGEST``) and the manifest, and
    by the SIL into every log it writes."""
    return "sha256:" + hashlib.sha256(source.encode() + b"\0" + header.encode()).hexdigest()


def _shape(sparsity):
    return [sparsity.size1(), sparsity.size2()]


def _function_entry(f, work):
    return {
        "name": f.name(),
        "inputs": [{"name": f.name_in(i), "shape": _shape(f.sparsity_in(i))} for i in range(f.n_in())],
        "outputs": [{"name": f.name_out(i), "shape": _shape(f.sparsity_out(i))} for i in range(f.n_out())],
        "n_instructions": int(f.n_instructions()),
        "work": {f"sz_{key.lower()}": size for key, size in work[f.name()].items()},
    }


#: The body of a generated ``<name>_work`` function: the sizes it reports.
_WORK_SIZE = re.compile(r"if \(sz_(arg|res|iw|w)\) \*sz_\1 = (\d+);")


def work_sizes(source, functions):
    """The work sizes each function's generated ``<name>_work()`` reports, read from the C.

    They are what the runtime checks at init and what its static arrays must hold; they are not
    CasADi's ``sz_w()``, the work of its virtual machine (hundreds of doubles for a JEMRMS law,
    while the generated SX code keeps its work in local variables and asks for none).

    Parameters
    ----------
    source : str
        The generated C.
    functions : dict of str to casadi.Function
        The functions in it.

    Returns
    -------
    dict of str to dict
        Per function name, ``{"ARG": n, "RES": n, "IW": n, "W": n}``.
    """
    sizes = {}
    for f in functions.values():
        body = re.search(r"int " + re.escape(f.name()) + r"_work\([^)]*\) \{(.*?)\n\}", source, re.S)
        found = dict(_WORK_SIZE.findall(body.group(1))) if body else {}
        if set(found) != {"arg", "res", "iw", "w"}:
            raise RuntimeError(f"cannot read the work sizes of {f.name()} from the generated C")
        sizes[f.name()] = {key.upper(): int(found[key]) for key in ("arg", "res", "iw", "w")}
    return sizes


def manifest(model, functions, digest, work, code):
    """The manifest of a model's generated code (``generated/<model>/manifest.json``).

    Parameters
    ----------
    model : RobotModel
    functions : dict of str to casadi.Function
    digest : str
        The :func:`input_hash`.
    work : dict
        :func:`work_sizes` of the generated C.
    code : str
        The :func:`code_digest` of the generated C.

    Returns
    -------
    dict
        JSON-serialisable description: files, dimensions, conventions, parameters, functions.
    """
    name = model.name
    return {
        "model": name,
        "generator": f"codegen {__version__}",
        "casadi": ca.__version__,
        "pinocchio": pin.__version__,
        "input_hash": digest,
        "code_digest": code,
        "model_file": relative(model.model_file),
        "urdf": relative(model.urdf),
        **_derivation(model),
        "source": f"generated/{name}/{name}.c",
        "header": f"generated/{name}/{name}.h",
        "dims_header": f"generated/{name}/{name}_model.h",
        "library": relative(library_path(name, "shared")),
        "static_library": relative(library_path(name, "static")),
        "dimensions": {"nq": model.nv, "nv": model.nv, "k": model.k, "n": model.n, "m": model.m},
        "flexible_joints": list(model.flexible_joints),
        "actuated_joints": list(model.actuated_joints),
        "joint_kinds": list(model.joint_kinds),
        "end_effector_frame": model.ee_frame,
        "je_frame": model.je_frame,
        "task": list(model.task),
        "singularity_measure": "det(A)" if model.m + model.k == model.n else "det(A A^T)",
        "parameters": {
            "gravity": model.gravity.tolist(),
            "base_stiffness": model.base_stiffness.tolist(),
            "base_damping": model.base_damping.tolist(),
            "arm_damping": model.arm_damping.tolist(),
            "torque_limit": model.torque_limit.tolist(),
            "q_rest": model.q_rest.tolist(),
        },
        "control": {
            "zeta": model.control.zeta,
            "base_acceleration": model.control.base_acceleration,
            "nullspace": model.control.nullspace,
            "mc_task": list(model.control.mc_task),
            "mc_momentum": model.control.mc_momentum if model.control.mc_momentum == "coupling"
            else list(model.control.mc_momentum),
            "inputs": [{"name": n, "size": s} for n, s in input_layout(model)],
            "outputs": [{"name": n, "size": s} for n, s in output_layout(model)],
        },
        "parameter_ranges": {param: {"low": r.low, "high": r.high, "low_open": r.low_open, "text": r.text}
                             for param, r in PARAMETER_RANGES.items()},
        "max_steps": MAX_STEPS,
        "conventions": " ".join(CONVENTIONS.split()),
        "control_conventions": " ".join(CONTROL_CONVENTIONS.split()),
        "functions": [_function_entry(f, work) for f in functions.values()],
    }


def _derivation(model):
    """Manifest entries of a model whose URDF was derived (mount, locked joints, continuous
    joints: codegen/urdf.py); none for a URDF used as it is."""
    if model.urdf_text is None:
        return {}
    mount = model.mount
    return {
        "derived_urdf": f"generated/{model.name}/{model.name}.urdf",
        "mount": None if mount is None else {
            "joints": list(mount.joints), "stiffness": mount.stiffness.tolist(),
            "damping": mount.damping.tolist(), "mass": mount.mass, "inertia": list(mount.inertia)},
        "locked_joints": dict(model.locked),
    }


def dims_header(model, functions, digest, work, code):
    """C header with the model's dimensions and each function's work sizes as macros (``work``:
    :func:`work_sizes`), the input hash and the code digest (``code``)."""
    up = model.name.upper()
    lines = [
        f"/* {model.name}: dimensions and work-array sizes of the generated functions.",
        f" * Generated by codegen {__version__} from {relative(model.model_file)}. Do not edit. */",
        f"#ifndef {up}_MODEL_H", f"#define {up}_MODEL_H", "",
        f'#include "{model.name}.h" /* CasADi\'s prototypes of the functions below */', "",
        f'#define FBM_INPUT_HASH "{digest}" /* the model file, the URDF, the tool versions */',
        f'#define FBM_CODE_DIGEST "{code}" /* {model.name}.c and {model.name}.h */', "",
        f"#define {up}_NQ {model.nv} /* generalised coordinates q_all = [q_b; q_m] */",
        f"#define {up}_NV {model.nv} /* generalised velocities v_all */",
        f"#define {up}_NB {model.k} /* flexible (passive) coordinates k */",
        f"#define {up}_NA {model.n} /* actuated joints n */",
        f"#define {up}_NT {model.m} /* end-effector task rows m */", "",
    ]
    totals = {"ARG": 0, "RES": 0, "IW": 0, "W": 0}
    for f in functions.values():
        for key, size in work[f.name()].items():
            lines.append(f"#define {f.name().upper()}_SZ_{key} {size}")
            totals[key] = max(totals[key], size)
    lines.append("")
    lines += [f"#define {up}_SZ_{key} {size} /* the largest over all functions */"
              for key, size in totals.items()]
    lines += ["", *_runtime_aliases(model), "", f"#endif /* {up}_MODEL_H */", ""]
    return "\n".join(lines)


def _c_array(values):
    return "{" + ", ".join(repr(float(x)) for x in values) + "}"


def _runtime_aliases(model):
    """Model-independent names for the hand-written runtime (runtime_c/fbm_model.h)."""
    up, k_mom = model.name.upper(), model.control.momentum_rows(model.k)
    return [
        "/* Generic names used by the hand-written runtime (runtime_c/). */",
        f'#define FBM_MODEL_NAME "{model.name}"',
        f"#define FBM_FN(term) {model.name}_##term",
        f"#define FBM_NV {up}_NV", f"#define FBM_NB {up}_NB", f"#define FBM_NA {up}_NA",
        f"#define FBM_NT {up}_NT",
        f"#define FBM_NMOM {k_mom} /* momentum rows held by ctrl_mc */",
        f"#define FBM_SZ_ARG {up}_SZ_ARG", f"#define FBM_SZ_RES {up}_SZ_RES",
        f"#define FBM_SZ_IW {up}_SZ_IW", f"#define FBM_SZ_W {up}_SZ_W",
        f"#define FBM_Q_REST {_c_array(model.q_rest)} /* spring rest / initial posture (SI) */",
        f"#define FBM_TORQUE_LIMIT {_c_array(model.torque_limit)} /* N m or N */",
        f"#define FBM_PATH_DIRECTION {_c_array(model.path_direction)} /* unit, world frame */",
        f"#define FBM_PATH_LENGTH {model.path_length!r} /* m */",
        "/* The laws' interface (codegen/contract.py): offsets into their inputs, mode numbers. */",
        *c_macros(model),
    ]


def _banner(model, digest):
    return (f"/* {model.name}: generated by codegen {__version__} with CasADi {ca.__version__} "
            f"and Pinocchio {pin.__version__} from {relative(model.model_file)}.\n"
            f" * Input hash {digest}. Do not edit: run `make generate`.\n"
            f" * Every input pointer must be non-null (no null-means-zeros: codegen/emit/generate.py). */\n")


#: CasADi reads every input nonzero as ``arg[i]? arg[i][k] : 0`` (a null input means zeros).
_NULLABLE_INPUT = re.compile(r"arg\[(\d+)\]\? arg\[\1\]\[(\d+)\] : 0")


def require_inputs(source):
    """The generated C with every input read as ``arg[i][k]``: the callers (the runtime's
    ``genfn_call``, which refuses a null input, and the bench) always pass every input, and the
    branch of each null test made the compiler duplicate the code that follows it (``fd``
    29.2 -> 26.1 kB of machine code with the bench's clang build)."""
    out, count = _NULLABLE_INPUT.subn(r"arg[\1][\2]", source)
    if count == 0 or "? arg[" in out:
        raise RuntimeError("CasADi's input reads are not in the expected form")
    return out


#: CasADi's helper functions (``casadi_sq``, ``casadi_fabs``, ...), defined with external linkage.
_EXTERNAL_HELPER = re.compile(r"^casadi_real (casadi_\w+)\(", re.M)


def internal_helpers(source):
    """The generated C with CasADi's helpers ``static inline``: with external linkage and
    ``-fPIC`` (the Makefile's build) GCC must assume a helper can be interposed and calls it
    instead of inlining it, and every call spills every live floating-point register (a
    jemrms_sfa law called ``casadi_sq`` about 120 times); unused, a ``static inline`` one draws
    no warning."""
    return _EXTERNAL_HELPER.sub(r"static inline casadi_real \1(", source)


#: How CasADi ends the files it generates.
_CASADI_END = '#ifdef __cplusplus\n} /* extern "C" */\n#endif\n'


def write_generated(model, functions, folder):
    """Write the C source, its header, the dimensions header and the manifest into ``folder``."""
    digest = input_hash(model)
    gen = ca.CodeGenerator(f"{model.name}.c", CODEGEN_OPTIONS)
    for f in functions.values():
        gen.add(f)
    gen.generate(str(folder) + "/")
    texts = {}
    for suffix in (".c", ".h"):
        path = folder / f"{model.name}{suffix}"
        text = path.read_text()
        if not text.endswith(_CASADI_END):
            # CasADi does not report a failed write: a file cut short (a full disk) shows here
            raise OSError(errno.EIO, "CasADi wrote an incomplete file (is the disk full?)", str(path))
        if suffix == ".c":
            text = internal_helpers(require_inputs(text))
            work = work_sizes(text, functions)
        texts[suffix] = _banner(model, digest) + text
        path.write_text(texts[suffix])
    if model.urdf_text is not None:
        (folder / f"{model.name}.urdf").write_text(model.urdf_text)
    code = code_digest(texts[".c"], texts[".h"])
    (folder / f"{model.name}_model.h").write_text(dims_header(model, functions, digest, work, code))
    text = json.dumps(manifest(model, functions, digest, work, code), indent=2, sort_keys=False) + "\n"
    (folder / "manifest.json").write_text(text)


def _temporary_prefix(name):
    return f".tmp-{name}-"


def _check_owner(destination, model):
    """Refuse to replace a folder that holds another model file's generated code, or that is not
    a generated folder at all (a model copied elsewhere keeps its name, so its default
    destination is the original's ``generated/<name>/``)."""
    if not destination.exists() or not any(destination.iterdir()):
        return
    try:
        owner = json.loads((destination / "manifest.json").read_text()).get("model_file")
    except (OSError, ValueError, AttributeError):
        raise ModelError(f"{relative(destination)}/ exists and is not a generated folder (no readable "
                         "manifest.json): move it away first") from None
    if owner != relative(model.model_file):
        raise ModelError(f"{relative(destination)}/ holds the code generated from {owner}, not from "
                         f"{relative(model.model_file)}: give this model its own name (its folder and "
                         "its name field)")


def generate(model_ref, destination=None, into=None):
    """Generate the C code of a model.

    Parameters
    ----------
    model_ref : str or Path
        A model name under ``models/``, a model folder or a model file.
    destination : Path, optional
        Output folder; ``generated/<model>/`` by default.  Replaced as a whole, and only when
        generation succeeded; left as it is (the manifest touched) when the new files are the
        same bytes.
    into : Path, optional
        A parent folder instead: the output is ``into/<model>/`` (ignored with ``destination``).

    Raises
    ------
    ModelError
        The model is not valid, or ``destination`` holds another model file's generated code or
        is not a generated folder.

    Returns
    -------
    Path
        The output folder.
    """
    model = load_model(model_ref)
    if destination is None:
        destination = Path(into) / model.name if into else generated_dir(model.name)
    destination = Path(destination)
    _check_owner(destination, model)
    functions = derive_model(model)
    parent = destination.parent
    parent.mkdir(parents=True, exist_ok=True)
    with exclusive(parent / f".lock-{destination.name}"):
        recover_tree(destination)
        _check_owner(destination, model)
        for stale in parent.glob(_temporary_prefix(destination.name) + "*"):  # left by a killed run
            shutil.rmtree(stale, ignore_errors=True)
        staging = Path(tempfile.mkdtemp(dir=parent, prefix=_temporary_prefix(destination.name)))
        try:
            write_generated(model, functions, staging)
            digest = load_manifest(model.name, staging)["code_digest"]  # not the destination's: a
            # concurrent run may swap in its own tree as soon as the lock is released
            if same_tree(staging, destination):
                os.utime(destination / "manifest.json")  # Make's stamp: up to date
            else:
                replace_tree(staging, destination)
        finally:
            shutil.rmtree(staging, ignore_errors=True)
    save_functions(functions, cache_folder(model.name, digest))
    return destination
