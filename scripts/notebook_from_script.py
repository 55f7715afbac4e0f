#!/usr/bin/env python3
"""docs/python_example.py -> docs/python_example.ipynb: the script's `# %%` cells (`# %% [markdown]` ones
as text) as a notebook, so that the two never differ. Usage: python3 scripts/notebook_from_script.py SCRIPT NOTEBOOK"""
import json
import re
import sys

source = open(sys.argv[1]).read()
cells = []
for chunk in re.split(r"^# %%", source, flags=re.M)[1:]:
    markdown = chunk.startswith(" [markdown]")
    lines = chunk.split("\n", 1)[1].strip("\n").splitlines() if "\n" in chunk else []
    if markdown:
        lines = [line[2:] if line.startswith("# ") else line.lstrip("#") for line in lines]
    text = [line + "\n" for line in lines[:-1]] + lines[-1:]
    cell = {"cell_type": "markdown" if markdown else "code", "metadata": {}, "source": text}
    if not markdown:
        cell.update({"execution_count": None, "outputs": []})
    cells.append(cell)
notebook = {"cells": cells, "nbformat": 4, "nbformat_minor": 5,
            "metadata": {"kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
                         "language_info": {"name": "python"}}}
with open(sys.argv[2], "w") as f:
    f.write(json.dumps(notebook, indent=1) + "\n")
