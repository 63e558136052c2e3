"""Validation figures: the paper's figures remade with the reference set (docs/validation.md).

``python -m validation [OUT_DIR]`` (``make figures``) writes every figure;
each ``fig*.py`` module has ``make(out_dir) -> Path``. matplotlib is imported here only.
"""
