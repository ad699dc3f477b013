"""Sphinx extension of the skyreach docs: what the pages must not keep by hand.

- ``{skyreach-keys}`` (optionally a section name as argument): the table of every scenario key with its
  default, unit and meaning, from the scenario schema (``skyreach.scenario.keys``), the same source
  ``skyreach keys`` prints.
- ``{skyreach-metrics}``: the study metrics table from ``skyreach.studies.metrics.metrics_markdown()``;
  the directive's content (markdown table rows) is appended for the variables that are not metrics.
- ``{skyreach-cli}``: ``skyreach --help`` and every subcommand's, from the CLI's own parser.
- Doxygen: ``doxygen`` is run on ``config-inited`` into ``<build dir>/doxygen`` (never into the source
  tree), with the headers' plain ``//`` comments read as documentation (``doxygen_filter.py``);
  breathe reads its XML.
- ``build-finished``: every name of ``skyreach.__all__`` must be documented in the Python domain,
  else the build warns (an error with ``-W``).
"""

from __future__ import annotations

import importlib
import inspect
import re
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.application import Sphinx
from sphinx.config import Config
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

LOG = logging.getLogger(__name__)
HERE = Path(__file__).resolve().parent

_CODE = re.compile(r"`([^`]+)`")


def _inline(text: str) -> list[nodes.Node]:
    """Plain text with `code` spans as literal nodes."""
    out: list[nodes.Node] = []
    pos = 0
    for m in _CODE.finditer(text):
        if m.start() > pos:
            out.append(nodes.Text(text[pos : m.start()]))
        out.append(nodes.literal(m.group(1), m.group(1)))
        pos = m.end()
    if pos < len(text):
        out.append(nodes.Text(text[pos:]))
    return out


def _table(header: list[str], rows: list[list[str]], widths: list[int], table_id: str) -> nodes.table:
    table = nodes.table(classes=["skyreach-generated", table_id])
    group = nodes.tgroup(cols=len(header))
    table += group
    for w in widths:
        group += nodes.colspec(colwidth=w)

    def row(cells: list[str]) -> nodes.row:
        r = nodes.row()
        for cell in cells:
            entry = nodes.entry()
            entry += nodes.paragraph("", "", *_inline(cell))
            r += entry
        return r

    head = nodes.thead()
    head += row(header)
    group += head
    body = nodes.tbody()
    for cells in rows:
        body += row(cells)
    group += body
    return table


def markdown_rows(text: str) -> list[list[str]]:
    """The cells of markdown table rows (``| a | b |``), with ``\\|`` kept as a literal bar."""
    rows = []
    for line in text.strip().splitlines():
        line = line.strip()
        if not line.startswith("|"):
            continue
        cells = re.split(r"(?<!\\)\|", line.strip("|"))
        rows.append([c.strip().replace("\\|", "|") for c in cells])
    return rows


def keys_rows(section: str | None = None) -> list[list[str]]:
    """One row per scenario key: key, default (paper-10hz), unit, meaning (with the choices)."""
    from skyreach import scenario

    defaults = scenario.load_scenario(scenario.DEFAULT_SCENARIO)
    sections = list(scenario.SECTIONS) + [scenario.FAULTS] if section is None else [section]
    rows = []
    for sec in sections:
        for key in scenario.keys(sec):
            if sec == scenario.FAULTS:
                dotted, shown = f"faults[i].{key.name}", "–"
            else:
                dotted = key.dotted
                value = defaults.get_key(dotted)
                shown = "(not set)" if value is None else f"`{scenario.toml_value(value)}`"
            meaning = key.doc + (f" (one of {', '.join(f'`{c}`' for c in key.choices)})" if key.choices else "")
            rows.append([f"`{dotted}`", shown, key.unit or "–", meaning])
    return rows


class KeysDirective(SphinxDirective):
    optional_arguments = 1
    has_content = False

    def run(self) -> list[nodes.Node]:
        section = self.arguments[0] if self.arguments else None
        rows = keys_rows(section)
        return [_table(["key", "default (paper-10hz)", "unit", "meaning"], rows, [22, 14, 8, 56], "skyreach-keys")]


def metrics_rows(extra: str = "") -> list[list[str]]:
    from skyreach.studies.metrics import metrics_markdown

    return markdown_rows(metrics_markdown()) + markdown_rows(extra)


class MetricsDirective(SphinxDirective):
    has_content = True
    option_spec = {"class": directives.class_option}

    def run(self) -> list[nodes.Node]:
        rows = metrics_rows("\n".join(self.content))
        return [_table(["variable", "dims", "unit", "meaning"], rows, [18, 10, 8, 64], "skyreach-metrics")]


def cli_help() -> list[tuple[str, str]]:
    """(command, its --help text) for ``skyreach`` and each subcommand, from the CLI's own parser."""
    import argparse
    import os

    from skyreach import cli

    os.environ["COLUMNS"] = "100"  # argparse wraps to the terminal's width; the page's is fixed
    parser = cli.build_parser()
    out = [("skyreach", parser.format_help())]
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                out.append((f"skyreach {name}", sub.format_help()))
                for subaction in sub._actions:  # skyreach sweep plot
                    if isinstance(subaction, argparse._SubParsersAction):
                        for subname, subsub in subaction.choices.items():
                            out.append((f"skyreach {name} {subname}", subsub.format_help()))
    return out


class CliDirective(SphinxDirective):
    has_content = False

    def run(self) -> list[nodes.Node]:
        out: list[nodes.Node] = []
        for command, text in cli_help():
            section = nodes.section(ids=[nodes.make_id(command)])
            section += nodes.title(command, command)
            section += nodes.literal_block(text, text, language="text")
            out.append(section)
        return out


# --------------------------------------------------------------------------- Doxygen

DOXYFILE = """
PROJECT_NAME           = skyreach
OUTPUT_DIRECTORY       = {out}
INPUT                  = {inputs}
FILE_PATTERNS          = *.hpp
RECURSIVE              = YES
EXCLUDE_PATTERNS       = */*_impl.hpp
EXCLUDE_SYMBOLS        = detail *_detail fingerprint_detail snapshot_detail record_channels
INPUT_FILTER           = "{python} {filter}"
FILTER_SOURCE_FILES    = NO
GENERATE_XML           = YES
GENERATE_HTML          = NO
GENERATE_LATEX         = NO
EXTRACT_ALL            = YES
EXTRACT_PRIVATE        = NO
EXTRACT_STATIC         = YES
HIDE_UNDOC_CLASSES     = NO
JAVADOC_AUTOBRIEF      = YES
MARKDOWN_SUPPORT       = NO
AUTOLINK_SUPPORT       = NO
FULL_PATH_NAMES        = YES
STRIP_FROM_PATH        = {strip}
STRIP_FROM_INC_PATH    = {strip}
ENABLE_PREPROCESSING   = YES
MACRO_EXPANSION        = YES
PREDEFINED             = SKYREACH_DOXYGEN=1
QUIET                  = YES
WARNINGS               = NO
WARN_IF_UNDOCUMENTED   = NO
"""


def run_doxygen(app: Sphinx, config: Config) -> None:
    out = Path(app.outdir).parent / "doxygen"
    config.breathe_projects = {"skyreach": str(out / "xml")}
    doxygen = shutil.which("doxygen")
    if doxygen is None:
        raise RuntimeError("doxygen is not on PATH: apt-get install doxygen (the C++ reference needs it)")
    inputs: list[Path] = [Path(p) for p in config.skyreach_doxygen_input]
    out.mkdir(parents=True, exist_ok=True)
    doxyfile = out / "Doxyfile"
    doxyfile.write_text(
        DOXYFILE.format(
            out=out,
            inputs=" ".join(str(p) for p in inputs),
            python=sys.executable,
            filter=HERE / "doxygen_filter.py",
            strip=" ".join(str(p.parent) for p in inputs),
        ),
        encoding="utf-8",
    )
    subprocess.run([doxygen, str(doxyfile)], check=True, cwd=out)
    # Each type shows its header (#include <skyreach/...>) as text: the header files themselves are
    # not pages of the reference, so the include must not link to them.
    for xml in (out / "xml").glob("*.xml"):
        text = xml.read_text(encoding="utf-8")
        fixed = re.sub(r'<includes refid="[^"]*"', "<includes", text)
        if fixed != text:
            xml.write_text(fixed, encoding="utf-8")


# --------------------------------------------------------------------------- public API check


def documented_python_names(app: Sphinx) -> set[str]:
    return set(app.env.get_domain("py").objects)  # type: ignore[attr-defined]


def undocumented_public_names(documented: set[str]) -> list[str]:
    """The names of ``skyreach.__all__`` that no documented dotted name (``documented``: the Python
    domain's objects, or a built site's objects.inv) is: each is documented where it is defined, or
    under a package that re-exports it. The build (check_public_api) and tests/docs both ask."""
    import skyreach

    missing = []
    for name in skyreach.__all__:
        if name == "__version__":
            continue
        obj = getattr(skyreach, name)
        if inspect.ismodule(obj):
            found = obj.__name__ in documented
        else:
            found = any(doc.rpartition(".")[2] == name and _lookup(doc) is obj for doc in documented)
        if not found:
            missing.append(name)
    return missing


def check_public_api(app: Sphinx, exception: Exception | None) -> None:
    if exception is not None or app.builder.name != "html":
        return
    missing = undocumented_public_names(documented_python_names(app))
    if missing:
        LOG.warning("public names of skyreach.__all__ not in the API reference: %s", ", ".join(missing))


def plain_docstring(app: Sphinx, what: str, name: str, obj: object, options: Any, lines: list[str]) -> None:
    """The package's docstrings are plain text in which ``|x|`` is an absolute value, not a reST
    substitution: escape the bars (roles such as :func:`x` still work)."""
    lines[:] = [line.replace("|", "\\|") for line in lines]


def _lookup(dotted: str) -> object:
    """The object a documented dotted name is (None when it cannot be imported)."""
    parts = dotted.split(".")
    for cut in range(len(parts) - 1, 0, -1):
        try:  # imported here: with -j, the modules were imported by the reading processes only
            module = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        if module is not None:
            obj: object = module
            for attr in parts[cut:]:
                obj = getattr(obj, attr, None)
            return obj
    return None


def resolve_short_name(app: Sphinx, env: Any, node: Any, contnode: nodes.Node) -> nodes.Node | None:
    """The docstrings name skyreach's own objects as their modules see them (``:func:`load_scenario```,
    ``:mod:`spec```, ``:class:`skyreach.Run```: a re-export). Resolve such a name when exactly one
    documented skyreach object ends with it; anything else stays unresolved (and fails the build)."""
    if node.get("refdomain") != "py":
        return None
    target = node["reftarget"].lstrip("~.").replace("::", ".")  # pybind11 may print a C++ name
    short = target.removeprefix("skyreach.")
    objects = env.get_domain("py").objects
    hits = sorted(name for name in objects if name.startswith("skyreach.") and (name.endswith("." + short)))
    parts = short.split(".")
    while not hits and len(parts) > 1:  # a module path the object is re-exported from
        parts = parts[1:]
        tail = "." + ".".join(parts)
        hits = sorted(name for name in objects if name.startswith("skyreach.") and name.endswith(tail))
    if len(hits) > 1:  # one object under several names (a package re-exports it): the shortest name
        objs = {id(_lookup(h)) for h in hits}
        if len(objs) == 1 and None not in {_lookup(h) for h in hits}:
            hits = [min(hits, key=len)]
    if len(hits) > 1:  # prefer the object of the module the reference was written in
        module = node.get("py:module") or ""
        near = [h for h in hits if h.startswith(module + ".")] if module else []
        hits = near if len(near) == 1 else hits
    if len(hits) != 1:
        return None
    from sphinx.util.nodes import make_refnode

    entry = objects[hits[0]]
    return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id, contnode, hits[0])


def setup(app: Sphinx) -> dict[str, Any]:
    app.connect("missing-reference", resolve_short_name)
    app.connect("autodoc-process-docstring", plain_docstring)
    app.add_config_value("skyreach_doxygen_input", [], "env")
    app.add_directive("skyreach-keys", KeysDirective)
    app.add_directive("skyreach-metrics", MetricsDirective)
    app.add_directive("skyreach-cli", CliDirective)
    app.connect("config-inited", run_doxygen)
    app.connect("build-finished", check_public_api)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
