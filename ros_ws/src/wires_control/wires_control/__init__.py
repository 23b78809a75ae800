"""Hierarchical dynamic-inversion attitude control, pseudo-inputs, servo models, pitch SAS and analysis tools."""
