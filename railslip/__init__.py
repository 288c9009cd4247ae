"""railslip: wheel-slip brake control of railway vehicles."""
