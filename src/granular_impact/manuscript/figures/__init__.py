"""One module per figure of the manuscript (``figN_<subject>``), each with ``draw`` (the
picture from tables) and ``make`` (select the data, draw, save). ``style`` is the house look,
``selection`` picks the data a figure shows, ``stop_fits`` draws the stopping-law fits (figures
4 and 8), ``provenance`` writes the PDF with the digest of what it read."""
