"""The folder-in, folder-out bodies of the lab's stages: each reads a stage's input folders,
runs the science of ``analysis`` on every run or group, and writes its output folder whole."""
