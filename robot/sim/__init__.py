"""MuJoCo simulation of PARA-SILSROB: scene, tissue, contacts, guards, endoscope rendering."""
