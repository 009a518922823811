"""Identification of drive and plant parameters from traces (IDIM-LS, output-error,
closed-loop output-error)."""
