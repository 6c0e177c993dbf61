"""Independent verification of the stickslip engine (issue 6): checker and fuzz campaign."""
