"""The network (EfficientNetV2-B0 regressor) and its checkpoint format."""
