"""Learning from simulated data: chatter labels, features, classifiers, honest evaluation (thesis ch. 9).

Modules
-------
chatter_dataset  simulated records of a speed x depth grid or of jittered random points: the class
                 the signal shows, the Floquet type, features, STFT / tool-locus images (threads or
                 the resumable sweep engine)
features         chatter features of a two-channel record (synchronous average, once-per-tooth
                 section, noise-corrected coherent residual) and the signal class of a clean record
evaluation       speed- and depth-blocked folds, independent set, Wilson intervals; one-feature
                 thresholds, features + gradient boosting (scikit-learn), CNNs, coordinates-only kNN
cnn              ChatterCNN, a PyTorch CNN with the scikit-learn estimator contract
model            ChatterModel: a versioned saved detector (train / predict / monitor) and
                 read_record for CSV / NPZ / WAV recordings

torch and scikit-learn are optional: ``pip install -c constraints.txt -e ".[ml]"``.
"""
