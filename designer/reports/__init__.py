"""``designer report``: one self-contained HTML page of a results folder."""
