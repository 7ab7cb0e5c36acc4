"""One module per figure of the manuscript (``figN_<subject>``), each with ``draw`` (the
picture from tables) and ``make`` (select the data, draw, save); ``common`` holds the style."""
