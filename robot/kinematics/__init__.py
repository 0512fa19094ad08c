"""Pinocchio kinematics of PARA-SILSROB: model, loop closures, frames, platform and RCM IK.

Imports no MuJoCo (a layer test checks it).
"""
