"""The reproduction harness: the paper's analyses, their report rows and the runner.

- `trainss.harness.report`: the rows of the paper-versus-trainss report (`Check`
  and its kinds and verdicts, the notes of ``docs/paper-notes.md``) and the
  ``script_main`` of an analysis run as a script;
- `trainss.harness.reproduce`: `reproduce(out_dir, ...)` runs every analysis
  (``trainss reproduce`` on the command line) and writes the PNGs and
  ``report.md``, ``report.html`` and ``report.json``;
- `trainss.harness.analyses`: one module per figure or study of the paper, with
  their shared helpers in its private modules (``_figures``: off-screen figures;
  ``_travelling_force``: the Figs. 11-16 study of the response to a travelling
  force).

The harness sits above the library (it imports `trainss` and nothing below
imports it) and is not part of ``trainss.__all__``.
"""
