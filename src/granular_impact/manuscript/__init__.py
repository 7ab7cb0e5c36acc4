"""The paper: the numbers the text quotes (``values``), its build (``build``) and the figures
(``figures``, one module per figure)."""
