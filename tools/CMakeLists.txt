# tools: everything around the ECU application: the vehicle simulator and the
# dataset generator, the DBC code generator, feature extraction, training and
# evaluation scripts.
