name: baseline
description: "the turnout and traffic as configured"
source: "no change"
