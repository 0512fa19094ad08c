"""The study's comparators (its section 3.2), on the same splits as the CNN.

- `flow_ridge`: Farneback optical-flow statistics of consecutive frames (mean and 95th
  percentile magnitude, band power 0-2 Hz and 2-5 Hz of the mean magnitude over the last
  second) -> ridge regression (perception.evaluation.comparators.flow).
- `contour_ridge`: binary tissue mask and the contact patch around the tip (tissue area,
  perimeter, convexity; mean intensity, HSV-V mean and spread in the patch and in a ring
  around it) -> ridge regression (.contour).
- `tcn5`: a causal 5-frame 1D convolution head on the CNN's embedding (stride 1; ~0.67 s of
  context at the data set's 7.5 Hz, 0.83 s at the loop's 6 Hz), trained with the CNN's loss
  and callbacks on its frozen backbone, 5 seeds (.tcn).

`run_comparators` (.run) scores them with the CNN on the held-out sequences: median MAE/RMSE
across sequences, paired Wilcoxon on per-sequence MAE (CNN vs comparator) with effect size r,
and 1 s block-bootstrap CIs.
- `of2`: the CNN with the optical-flow magnitude as a 4th input channel, a second network
  trained beforehand (`silsim train --flow-channel`), scored from its checkpoint beside an
  optional control trained alike without the channel (.of2).
"""

from perception.evaluation.comparators.run import (
    COMPARATORS,
    TRAINED_HERE,
    ComparatorConfig,
    run_comparators,
)

__all__ = ["COMPARATORS", "TRAINED_HERE", "ComparatorConfig", "run_comparators"]
