"""Cross-compiles the SDOF controller for two Cortex-M targets and inspects the linked images.

Run through ``bash bench/embedded/build.sh [--json FILE]``. For each target:

* compiles ``sdof_target.cpp`` (the application: configure at start-up, step() per ADC sample)
  with arm-none-eabi-g++ ``-O2 -fno-exceptions -fno-rtti -ffunction-sections -fdata-sections``,
  asserts off (``NDEBUG``, ``EIGEN_NO_DEBUG``), and ``startup_cortex_m.c`` (vector table, reset
  handler) with arm-none-eabi-gcc, and links them with ``--gc-sections`` against newlib-nano
  (nosys stubs) and the target's linker script;
* reads ``arm-none-eabi-size`` (text, data, bss) and the symbol sizes (``nm``);
* builds the static call graph from the disassembly (``objdump -d``: every ``bl``/``b`` to
  another function, plus any odd ``.word`` literal equal to a function's address, i.e. a
  function pointer) and follows it from the two entry points of the application,
  ``target_step`` (the real-time path) and ``target_configure`` (start-up);
* reports, per entry point, the code it reaches (bytes), the soft-float double helpers it
  calls (``__aeabi_d*``, ``__aeabi_f2d``, ...), whether it reaches an allocator (malloc, calloc,
  realloc, free, _sbrk, operator new/delete) and by which call chain, and any indirect call
  (which the call graph cannot follow, so it is reported rather than ignored);
* lists the archive members the linker pulled in for an allocator (from the link map).

Exit status: 0 built and analysed; 1 a build step failed; 3 the toolchain is missing.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import dataclasses
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import sysconfig
from collections import deque
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
INCLUDE = REPO / "cpp" / "include"

TOOLCHAIN_HINT = "apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib"
TOOLCHAIN_MISSING = 3
PREFIX = "arm-none-eabi-"
TOOLS = ("gcc", "g++", "size", "nm", "objdump", "c++filt")

# Every object: C++17, the real-time build flags, asserts off (NDEBUG and EIGEN_NO_DEBUG: an
# eigen_assert would pull in newlib's __assert_func and fiprintf). EIGEN_DONT_VECTORIZE: Cortex-M
# has no SIMD unit Eigen could use; EIGEN_NO_IO: no <sstream>/<iosfwd> in a bare-metal image.
# Warnings are errors, as in the host C++ suite (the core's own headers; Eigen is -isystem).
COMMON_FLAGS = [
    "-mthumb",
    "-std=c++17",
    "-O2",
    "-fno-exceptions",
    "-fno-rtti",
    "-ffunction-sections",
    "-fdata-sections",
    "-DNDEBUG",
    "-DEIGEN_NO_DEBUG",
    "-DEIGEN_DONT_VECTORIZE",
    "-DEIGEN_NO_IO",
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Werror",
]
# The start-up file is C (C++ may not call main), built with the same code-generation flags.
C_FLAGS = [
    "-mthumb",
    "-std=c11",
    "-O2",
    "-ffunction-sections",
    "-fdata-sections",
    "-Wall",
    "-Wextra",
    "-Wpedantic",
    "-Werror",
]
LINK_FLAGS = ["-nostartfiles", "--specs=nano.specs", "--specs=nosys.specs", "-Wl,--gc-sections"]


@dataclasses.dataclass(frozen=True)
class Target:
    name: str
    cpu_flags: tuple[str, ...]
    scalar: str
    controller: str
    memory_script: str


TARGETS = (
    Target(
        "cortex-m7-double",
        ("-mcpu=cortex-m7", "-mfpu=fpv5-d16", "-mfloat-abi=hard"),
        "double",
        "skyreach::SdofController",
        "memory_cortex_m7.ld",
    ),
    Target(
        "cortex-m4f-float",
        ("-mcpu=cortex-m4", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"),
        "float",
        "skyreach::SdofControllerF",
        "memory_cortex_m4.ld",
    ),
)

ENTRY_STEP = "target_step"
ENTRY_CONFIGURE = "target_configure"

# Soft-float double-precision helpers of the ARM run-time ABI and their libgcc aliases: any call to
# one of these is double arithmetic (or a float<->double conversion) done in software.
SOFT_DOUBLE = re.compile(
    r"^(__aeabi_(d[a-z0-9]+|cd[a-z0-9]+|f2d|[ul]?[il]2d|ui2d|ul2d)"
    r"|__(add|sub|mul|div|neg)df3|__(eq|ne|lt|le|gt|ge|un|cmp)df2"
    r"|__fix(uns)?df[sd]i|__float(un)?[sd]idf|__extendsfdf2|__truncdfsf2)$"
)
ALLOCATORS = re.compile(
    r"^(_?(malloc|calloc|realloc|free|memalign|aligned_alloc|posix_memalign)(_r)?"
    r"|_malloc_r|_calloc_r|_realloc_r|_free_r|_sbrk(_r)?|nano_(malloc|free|calloc|realloc)"
    r"|_Zn[wa]j.*|_Zd[la]Pv.*)$"
)


class BuildError(RuntimeError):
    pass


# --------------------------------------------------------------------------- tools and inputs
def tool(name: str) -> str:
    return PREFIX + name


def missing_toolchain() -> str | None:
    """None if the cross toolchain, newlib-nano and libstdc++ for it are installed, else what is missing."""
    missing = [tool(t) for t in TOOLS if shutil.which(tool(t)) is None]
    if missing:
        return "not on PATH: " + ", ".join(missing)
    for target in TARGETS:
        for lib in ("libc_nano.a", "libstdc++_nano.a", "libnosys.a"):
            out = subprocess.run(
                [tool("g++"), "-mthumb", *target.cpu_flags, f"-print-file-name={lib}"],
                capture_output=True,
                text=True,
                check=False,
            ).stdout.strip()
            if not os.path.isabs(out):  # gcc echoes the bare name when it cannot find the file
                return f"{lib} for {' '.join(target.cpu_flags)} not found"
    probe = subprocess.run(
        [tool("g++"), "-mthumb", *TARGETS[0].cpu_flags, "-std=c++17", "-x", "c++", "-fsyntax-only", "-"],
        input="#include <cstdint>\n#include <cmath>\n#include <limits>\n",
        capture_output=True,
        text=True,
        check=False,
    )
    if probe.returncode != 0:
        return "the C++ standard headers for arm-none-eabi are missing:\n" + probe.stderr.strip()
    return None


def find_eigen(explicit: str | None) -> Path:
    """Eigen's include directory: --eigen, $SKYREACH_EIGEN_PREFIX, the cmeel-eigen of this Python
    (<site-packages>/cmeel.prefix, as in the README), or the system's /usr/include/eigen3."""
    candidates: list[Path] = []
    if explicit:
        candidates.append(Path(explicit))
    else:
        if os.environ.get("SKYREACH_EIGEN_PREFIX"):
            candidates.append(Path(os.environ["SKYREACH_EIGEN_PREFIX"]) / "include" / "eigen3")
        candidates.append(Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "include" / "eigen3")
        candidates.append(Path("/usr/include/eigen3"))
    for c in candidates:
        if (c / "Eigen" / "Core").is_file():
            return c
    raise BuildError(
        "Eigen not found in "
        + ", ".join(str(c) for c in candidates)
        + ". Pass --eigen <dir containing Eigen/Core>, set SKYREACH_EIGEN_PREFIX, or pip install cmeel-eigen."
    )


def run(cmd: list[str], log: list[str]) -> str:
    log.append("$ " + shlex.join(cmd))
    proc = subprocess.run(cmd, stdin=subprocess.DEVNULL, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise BuildError(f"command failed (exit {proc.returncode}):\n  $ {shlex.join(cmd)}\n{proc.stdout}{proc.stderr}")
    return proc.stdout


# --------------------------------------------------------------------------- build
def build(
    target: Target, eigen: Path, out_dir: Path, source: Path = HERE / "sdof_target.cpp"
) -> tuple[Path, Path, list[str]]:
    """Compiles source (default: the SDOF application) and the start-up code, links the image."""
    log: list[str] = []
    d = out_dir / target.name
    d.mkdir(parents=True, exist_ok=True)
    flags = [*COMMON_FLAGS, *target.cpu_flags]
    app_obj, start_obj = d / f"{source.stem}.o", d / "startup_cortex_m.o"
    elf, map_file = d / f"{source.stem}.elf", d / f"{source.stem}.map"
    scalar_define = "-DSKYREACH_TARGET_FLOAT=" + ("1" if target.scalar == "float" else "0")
    run(
        [
            tool("g++"),
            *flags,
            scalar_define,
            "-I",
            str(INCLUDE),
            "-isystem",
            str(eigen),
            "-c",
            str(source),
            "-o",
            str(app_obj),
        ],
        log,
    )
    run([tool("gcc"), *C_FLAGS, *target.cpu_flags, "-c", str(HERE / "startup_cortex_m.c"), "-o", str(start_obj)], log)
    run(
        [
            tool("g++"),
            *flags,
            *LINK_FLAGS,
            "-L",
            str(HERE),
            "-T",
            target.memory_script,
            f"-Wl,-Map={map_file}",
            str(app_obj),
            str(start_obj),
            "-o",
            str(elf),
        ],
        log,
    )
    return elf, map_file, log


# --------------------------------------------------------------------------- image analysis
@dataclasses.dataclass
class Function:
    name: str
    address: int
    size: int = 0
    calls: dict[str, int] = dataclasses.field(default_factory=dict)  # callee -> number of call sites
    indirect: int = 0  # blx/bx through a register (not a return)


FUNC_HEADER = re.compile(r"^([0-9a-f]+) <(.+)>:$")
INSN = re.compile(r"^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$")
TARGET_SYM = re.compile(r"<([^<>+]+)(\+0x[0-9a-f]+)?>")
CONDITION = r"(eq|ne|cs|hs|cc|lo|mi|pl|vs|vc|hi|ls|ge|lt|gt|le|al)?"
# Direct branches (incl. conditional ones inside IT blocks, e.g. blne) and indirect ones.
BRANCH = re.compile(rf"^(bl|blx|b|cbz|cbnz){CONDITION}(\.n|\.w)?$")
INDIRECT = re.compile(rf"^(blx|bx){CONDITION}$")


def berkeley_size(elf: Path, log: list[str]) -> dict[str, int]:
    lines = run([tool("size"), str(elf)], log).splitlines()
    text, data, bss = (int(v) for v in lines[1].split()[:3])
    return {"text": text, "data": data, "bss": bss}


def read_functions(elf: Path, log: list[str]) -> dict[str, Function]:
    funcs: dict[str, Function] = {}
    for line in run([tool("nm"), "--defined-only", "-S", str(elf)], log).splitlines():
        parts = line.split()
        if len(parts) == 4 and parts[2] in "tTwW":
            funcs[parts[3]] = Function(parts[3], int(parts[0], 16) & ~1, int(parts[1], 16))
    by_address = {f.address: f.name for f in funcs.values()}

    current: Function | None = None
    for line in run([tool("objdump"), "-d", "--no-show-raw-insn", str(elf)], log).splitlines():
        m = FUNC_HEADER.match(line)
        if m:
            name = m.group(2)
            current = funcs.setdefault(name, Function(name, int(m.group(1), 16)))
            continue
        m = INSN.match(line)
        if not m or current is None:
            continue
        mnemonic, operands = m.group(2), m.group(3)
        if mnemonic == ".word":
            value = int(operands.split()[0], 16) if operands.startswith("0x") else None
            # Thumb function pointers are odd; an odd literal equal to a function's address is a
            # pointer to it (conservatively an edge: it may be called).
            if value is not None and value & 1 and (value & ~1) in by_address:
                callee = by_address[value & ~1]
                current.calls[callee] = current.calls.get(callee, 0) + 1
            continue
        if INDIRECT.match(mnemonic) and re.match(r"^(r\d+|sb|sl|fp|ip)\b", operands):
            current.indirect += 1  # a call or jump through a register (bx lr is a return)
            continue
        if re.match(r"^(mov|ldr)(\.w)?$", mnemonic) and operands.startswith("pc,") and "[sp]" not in operands:
            current.indirect += 1  # computed jump (ldr pc, [sp], #4 is a return)
            continue
        if BRANCH.match(mnemonic):
            t = TARGET_SYM.search(operands)
            if t and t.group(1) != current.name:
                callee = t.group(1)
                current.calls[callee] = current.calls.get(callee, 0) + 1
    return funcs


def find_entry(funcs: dict[str, Function], entry: str) -> str:
    # Entry points live in an anonymous namespace: _ZN12_GLOBAL__N_1<len><name>...
    token = f"{len(entry)}{entry}"
    hits = [n for n in funcs if n == entry or (n.startswith("_ZN12_GLOBAL__N_1") and token in n)]
    if len(hits) != 1:
        raise BuildError(f"entry point {entry} not found exactly once in the image (found {hits})")
    return hits[0]


def reachable(funcs: dict[str, Function], root: str) -> dict[str, str | None]:
    """Breadth-first: every function reachable from root, with its parent on a shortest chain."""
    parent: dict[str, str | None] = {root: None}
    queue = deque([root])
    while queue:
        f = funcs.get(queue.popleft())
        if f is None:
            continue
        for callee in f.calls:
            if callee not in parent:
                parent[callee] = f.name
                queue.append(callee)
    return parent


def chain(parent: dict[str, str | None], leaf: str) -> list[str]:
    out = [leaf]
    while parent[out[-1]] is not None:
        out.append(parent[out[-1]])  # type: ignore[arg-type]
    return out[::-1]


def demangler(names: set[str], log: list[str]):
    ordered = sorted(names)
    if not ordered:
        return lambda n: n
    log.append(f"$ {tool('c++filt')} < ({len(ordered)} symbols)")
    proc = subprocess.run(
        [tool("c++filt")], input="\n".join(ordered) + "\n", capture_output=True, text=True, check=True
    )
    table = dict(zip(ordered, proc.stdout.splitlines(), strict=True))
    return lambda n: table.get(n, n)


def short(name: str, limit: int = 110) -> str:
    return name if len(name) <= limit else name[: limit - 3] + "..."


def is_own_code(mangled: str) -> bool:
    """skyreach, Eigen or the application itself (not a C/C++ run-time library function)."""
    return mangled.startswith("_Z") and any(k in mangled for k in ("8skyreach", "5Eigen", "12_GLOBAL__N_1"))


def entry_report(funcs: dict[str, Function], root: str, pretty) -> dict:
    parent = reachable(funcs, root)
    names = set(parent)
    soft_sites = 0
    soft_helpers: set[str] = set()
    for n in names:
        f = funcs.get(n)
        if f is None or SOFT_DOUBLE.match(n):
            continue  # helpers calling each other are not extra call sites in the caller's code
        for callee, count in f.calls.items():
            if SOFT_DOUBLE.match(callee):
                soft_sites += count
                soft_helpers.add(callee)
    allocators = sorted(n for n in names if ALLOCATORS.match(n))
    eigen_allocating = {
        n for n in names if "5Eigen" in n and n in funcs and any(ALLOCATORS.match(c) for c in funcs[n].calls)
    }
    alloc_chain = (
        [pretty(n) for n in chain(parent, min(allocators, key=lambda a: len(chain(parent, a))))] if allocators else []
    )
    indirect = sorted(pretty(n) for n in names if funcs.get(n) and funcs[n].indirect)
    # skyreach functions that call an allocator themselves (Eigen temporaries inlined into them)
    # or through Eigen: where to look in the core's sources.
    allocating_skyreach = (
        sorted(
            pretty(n)
            for n in names
            if "8skyreach" in n
            and n in funcs
            and any(ALLOCATORS.match(c) or c in eigen_allocating for c in funcs[n].calls)
        )
        if allocators
        else []
    )
    return {
        "root": pretty(root),
        "functions": len(names),
        "bytes": sum(funcs[n].size for n in names if n in funcs),
        "soft_double_calls": soft_sites,
        "soft_double_helpers": sorted(soft_helpers),
        "allocators": allocators,
        "allocation_chain": alloc_chain,
        "allocating_skyreach_functions": allocating_skyreach,
        "functions_with_indirect_calls": indirect,
        "reached": sorted((pretty(n) for n in names), key=str),
        "_names": names,
    }


def allocator_members(map_file: Path) -> list[str]:
    """Archive members the linker included for an allocator, as 'member <- referrer (symbol)'."""
    text = map_file.read_text(encoding="utf-8", errors="replace")
    head = text.split("Discarded input sections", 1)[0]
    lines = head.splitlines()
    out = []
    for i in range(len(lines) - 1):
        m = re.match(r"^\s+(\S+) \((\S+)\)$", lines[i + 1])
        if lines[i] and not lines[i].startswith(" ") and m and ALLOCATORS.match(m.group(2)):
            member = re.sub(r"^.*/", "", lines[i])
            referrer = re.sub(r"^.*/", "", m.group(1))
            out.append(f"{member} <- {referrer} ({m.group(2)})")
    return out


def analyse(target: Target, elf: Path, map_file: Path, log: list[str]) -> dict:
    sizes = berkeley_size(elf, log)
    funcs = read_functions(elf, log)
    step_root = find_entry(funcs, ENTRY_STEP)
    conf_root = find_entry(funcs, ENTRY_CONFIGURE)
    all_names = set(funcs) | {c for f in funcs.values() for c in f.calls}
    pretty = demangler(all_names, log)
    step = entry_report(funcs, step_root, pretty)
    conf = entry_report(funcs, conf_root, pretty)
    configure_only = conf["_names"] - step["_names"]
    step_names = step.pop("_names")
    conf.pop("_names")
    image_allocators = sorted(n for n in funcs if ALLOCATORS.match(n))
    return {
        "name": target.name,
        "cpu_flags": list(target.cpu_flags),
        "controller": target.controller,
        "scalar": target.scalar,
        "elf": str(elf),
        **sizes,
        "step_bytes": step["bytes"],
        "step_functions": step["functions"],
        "configure_bytes": conf["bytes"],
        "configure_only_bytes": sum(funcs[n].size for n in configure_only if n in funcs),
        "soft_double_calls_in_step": step["soft_double_calls"],
        "soft_double_helpers_in_step": step["soft_double_helpers"],
        "soft_double_calls_in_configure": conf["soft_double_calls"],
        "allocators_reachable_from_step": step["allocators"],
        "allocators_reachable_from_configure": conf["allocators"],
        "configure_allocation_chain": conf["allocation_chain"],
        "configure_allocating_skyreach_functions": conf["allocating_skyreach_functions"],
        "allocators_in_image": image_allocators,
        "allocator_archive_members": allocator_members(map_file),
        "indirect_calls_in_step": step["functions_with_indirect_calls"],
        "step_reaches": step["reached"],
        "step_library_calls": sorted(pretty(n) for n in step_names if not is_own_code(n)),
    }


# --------------------------------------------------------------------------- driver
def build_and_analyse(target: Target, eigen: Path, out_dir: Path) -> tuple[dict, list[str]]:
    elf, map_file, log = build(target, eigen, out_dir)
    return analyse(target, elf, map_file, log), log


def print_table(results: list[dict]) -> None:
    head = (
        f"{'target':<18} {'text':>7} {'data':>5} {'bss':>5} {'step()':>7} {'configure()':>12} "
        f"{'soft-double calls in step':>26} {'alloc in step':>14} {'alloc in configure':>19}"
    )
    print(head)
    print("-" * len(head))
    for r in results:
        print(
            f"{r['name']:<18} {r['text']:>7} {r['data']:>5} {r['bss']:>5} {r['step_bytes']:>7} "
            f"{r['configure_bytes']:>12} "
            f"{r['soft_double_calls_in_step']:>26} {('yes' if r['allocators_reachable_from_step'] else 'no'):>14} "
            f"{('yes' if r['allocators_reachable_from_configure'] else 'no'):>19}"
        )
    print("\nbytes: text/data/bss from arm-none-eabi-size (bss without the reserved stack and heap);")
    print("step()/configure(): code reachable from target_step / target_configure in the call graph")
    print("(shared library code counted in both).")
    for r in results:
        print(f"\n[{r['name']}] {r['controller']}, {' '.join(r['cpu_flags'])}")
        print(
            f"  step() reaches {r['step_functions']} functions, {r['step_bytes']} bytes; outside skyreach/Eigen: "
            + (", ".join(r["step_library_calls"]) or "none")
        )
        if r["soft_double_helpers_in_step"]:
            print("  soft-double helpers called from step(): " + ", ".join(r["soft_double_helpers_in_step"]))
        if r["indirect_calls_in_step"]:
            print("  indirect calls (not followed) in: " + "; ".join(short(n) for n in r["indirect_calls_in_step"]))
        print(
            f"  configure() reaches {r['configure_bytes']} bytes ({r['configure_only_bytes']} not shared with step()), "
            f"{r['soft_double_calls_in_configure']} soft-double call sites"
        )
        if r["configure_allocation_chain"]:
            print("  configure() allocates: " + "\n      -> ".join(short(n) for n in r["configure_allocation_chain"]))
        if r["configure_allocating_skyreach_functions"]:
            print(
                "  skyreach functions that allocate (directly or in a called Eigen routine):\n      "
                + "\n      ".join(short(n) for n in r["configure_allocating_skyreach_functions"])
            )
        if r["allocator_archive_members"]:
            print(
                "  link map, archive members pulled in for an allocator:\n      "
                + "\n      ".join(r["allocator_archive_members"])
            )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", type=Path, help="write the results as JSON to this file")
    ap.add_argument("--eigen", help="Eigen include directory (the one containing Eigen/Core)")
    ap.add_argument("--build-dir", type=Path, default=REPO / "build" / "embedded", help="default: build/embedded")
    ap.add_argument("--jobs", type=int, default=2, help="targets built in parallel (default 2)")
    ap.add_argument("--verbose", action="store_true", help="print every command")
    args = ap.parse_args(argv)

    why = missing_toolchain()
    if why:
        print(
            f"error: the arm-none-eabi cross toolchain is missing ({why}).\nInstall it with:\n  {TOOLCHAIN_HINT}",
            file=sys.stderr,
        )
        return TOOLCHAIN_MISSING
    try:
        eigen = find_eigen(args.eigen)
        version = subprocess.run(
            [tool("g++"), "--version"], capture_output=True, text=True, check=True
        ).stdout.splitlines()[0]
        print(
            f"toolchain: {version}\neigen:     {eigen}\nflags:     {' '.join(COMMON_FLAGS)}\n"
            f"link:      {' '.join(LINK_FLAGS)}\n"
        )
        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            outcomes = list(pool.map(lambda t: build_and_analyse(t, eigen, args.build_dir), TARGETS))
    except BuildError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    results = [r for r, _ in outcomes]
    if args.verbose:
        for _, log in outcomes:
            print("\n".join(log))
        print()
    print_table(results)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(
            json.dumps(
                {"toolchain": version, "flags": COMMON_FLAGS, "link_flags": LINK_FLAGS, "targets": results}, indent=2
            )
            + "\n",
            encoding="utf-8",
        )
        print(f"\nwritten {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
