"""What the loop imports at run time: preprocessing, estimator, uncertainty, guardrails, ONNX.

Imports nothing of training or evaluation (a layer test checks it).
"""
