"""The names of the shading methods, each list written once: the frame description, its check,
the GL programs, the command line's --shading and the accuracy study all read them from here
(no numpy, so the command line imports it cheaply). The lighting models are config values
(dodgeshade.config.keys.LIGHTING_MODELS)."""

METHODS = ("phong", "normalmap", "flat", "unlit")  # a Draw's method; one GL program each
LIT_METHODS = ("phong", "normalmap", "flat")  # the methods the reflection model lights
SHADINGS = ("auto", *LIT_METHODS)  # what --shading may force on every lit object (auto: the game's own)
