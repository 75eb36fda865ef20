"""Check data of docs/reference-model.md (not model parameters): values our computations must reproduce."""

# docs/reference-model.md §6.2 / §6.3: final joint angles (degrees, printed to 1e-6)
ARM_A_FINAL_DEG = [4.696349, 26.814936, -13.370807, -79.956598, 15.307610, 46.448951, 1.924217]
ARM_B_FINAL_DEG = [1.712376, 2.940671, -6.212564, 1.110250, -7.686711, -5.601651, 0.114218, -6.107027,
                   10.605791, 0.190045]
