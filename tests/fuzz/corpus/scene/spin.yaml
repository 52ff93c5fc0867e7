seed: 1
%ÿ