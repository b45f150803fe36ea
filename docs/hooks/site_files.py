"""MkDocs hook of the findpath site (``hooks:`` in mkdocs.yml).

* ``results/``: the committed results (figures, reports, models) are copied into the site under
  ``results/``, so a page at the docs root links ``results/x.png`` exactly as the README does,
  and a page one folder down ``../results/x.png``. The reports (``*.md``) become pages outside the
  navigation; raw data files (``*.npz``) stay out.
* ``examples/``: the example scripts, as files to download.
* Lists: GitHub starts a list right after a paragraph line, Python-Markdown needs a blank line
  before it; the pages (and the results' reports) are written for both, so one is added.
* ``cli.md``: generated from the ``findpath`` command's own parser (``findpath VERB --help`` of
  every subcommand), so the page is never out of date.
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

from mkdocs.structure.files import File, InclusionLevel

ROOT = Path(__file__).resolve().parents[2]
#: what of results/ goes into the site
RESULT_SUFFIXES = {".png", ".md", ".json", ".zip"}
#: files of results/ that are not for the site: the reproduction's snippet for the README
#: (its links are relative to the repository root)
SKIP = {"README_SNIPPET.md"}
CLI_PAGE = "cli.md"


def _cli_markdown() -> str:
    sys.path.insert(0, str(ROOT))
    os.environ["COLUMNS"] = "100"  # argparse wraps the help at the terminal's width
    from agents.cli import COMMANDS, build_parser

    lines = ["# The `findpath` command", "",
             "Every subcommand's own `--help`, generated from its parser when the site is built. "
             "Errors a user can cause (bad values, missing files, invalid scenarios, "
             "incompatible models) are one line on stderr and exit status 2; "
             "`FINDPATH_DEBUG=1` shows the traceback.", "",
             "```text", build_parser("reproduce").format_usage().strip(), "```", ""]
    lines += ["| command | what it does |", "|---|---|"]
    lines += [f"| [`findpath {name}`](#findpath-{name}) | {help_} |"
              for name, (_, help_) in COMMANDS.items()]
    for name in COMMANDS:
        parser = build_parser(name)
        sub = next(a for a in parser._actions if a.dest == "command").choices[name]
        lines += ["", f"## findpath {name}", "", "```text", sub.format_help().strip(), "```"]
    return "\n".join(lines) + "\n"


LIST_ITEM = re.compile(r"^(?:[-*+] |\d+\. )")


def _blank_line_before_lists(markdown: str) -> str:
    out: list[str] = []
    fenced = False
    for line in markdown.split("\n"):
        if line.lstrip().startswith("```"):
            fenced = not fenced
        prev = out[-1] if out else ""
        if (not fenced and LIST_ITEM.match(line) and prev.strip() and not LIST_ITEM.match(prev)
                and not prev.startswith((" ", "\t", "|", "#"))):
            out.append("")
        out.append(line)
    return "\n".join(out)


def on_page_markdown(markdown, page, config, files):
    return _blank_line_before_lists(markdown)


def on_files(files, config):
    use_urls = config["use_directory_urls"]
    site_dir = config["site_dir"]
    for top, suffixes in (("results", RESULT_SUFFIXES), ("examples", {".py"})):
        for path in sorted((ROOT / top).rglob("*")):
            if path.is_file() and path.suffix in suffixes and path.name not in SKIP:
                rel = path.relative_to(ROOT).as_posix()
                f = File(rel, str(ROOT), site_dir, use_urls)
                if f.is_documentation_page():
                    f.inclusion = InclusionLevel.NOT_IN_NAV
                files.append(f)
    files.append(File.generated(config, CLI_PAGE, content=_cli_markdown()))
    return files
