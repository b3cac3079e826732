import os

import torch

# Small ops stall on these 2-vCPU VMs with 2 intra-op threads (see docs); tests run with one
# thread unless TORCHRL_SRL_TEST_THREADS says otherwise. Library code never sets this itself.
torch.set_num_threads(int(os.environ.get("TORCHRL_SRL_TEST_THREADS", "1")))
