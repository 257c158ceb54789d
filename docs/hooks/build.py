"""MkDocs hooks (mkdocs.yml `hooks:`): what the documentation takes from the code at build
time, so nothing is typed twice.

- the CLI reference: `<!-- league-cli-reference -->` in a page becomes the Markdown that
  `league.cli_reference.render_markdown()` renders from the argparse parser;
- the zoo's training curves (agents/zoo/NAME/curves.png, package data beside each model
  card) are published at zoo/NAME/curves.png, where the zoo page shows them.
"""

from __future__ import annotations

from pathlib import Path

from mkdocs.structure.files import File

ROOT = Path(__file__).resolve().parents[2]
CLI_MARKER = "<!-- league-cli-reference -->"


def on_files(files, config):
    agents = ROOT / "agents"
    for image in sorted((agents / "zoo").glob("*/*.png")):
        files.append(File(str(image.relative_to(agents)), str(agents), config["site_dir"],
                          config["use_directory_urls"]))
    return files


def on_page_markdown(markdown, page, config, files):
    if CLI_MARKER in markdown:
        from league.cli_reference import render_markdown

        markdown = markdown.replace(CLI_MARKER, render_markdown())
    return markdown
