# empty

