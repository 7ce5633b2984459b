"""Learning from simulated data: chatter datasets and a small CNN classifier (thesis ch. 9).

Modules
-------
chatter_dataset  simulated STFT / tool-locus images with Floquet labels (via rotorlab.sweep)
cnn              ChatterCNN, a PyTorch CNN with the scikit-learn estimator contract
                 (torch is optional: ``pip install -c constraints.txt -e ".[ml]"``)
"""
